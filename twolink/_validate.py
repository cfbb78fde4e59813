"""Small input checks shared by the public functions."""

from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError, ShapeError
from .params import RobotParams

DEFAULT_PARAMS = RobotParams()


def params_or_default(p: RobotParams | None) -> RobotParams:
    if p is None:
        return DEFAULT_PARAMS
    if not isinstance(p, RobotParams):
        raise ShapeError(f"params must be a twolink.RobotParams, got {type(p).__name__}")
    return p


def pair_array(value, name: str) -> np.ndarray:
    """Return ``value`` as a float array whose last axis has length 2, all finite."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be numeric with last axis of length 2, got {value!r}") from None
    if a.ndim == 0 or a.shape[-1] != 2:
        raise ShapeError(f"{name} must have a last axis of length 2 (joint 1, joint 2), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name} must be finite, got {a!r}")
    return a


def finite_array(value, name: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be numeric, got {value!r}") from None
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name} must be finite, got {a!r}")
    return a


def positive_time(value, name: str) -> None:
    """Refuse a duration or period (s) that is not a finite number > 0."""
    if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be a finite time > 0 s, got {value!r}")
