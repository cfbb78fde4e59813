"""Robot parameters of the course's planar RR arm."""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, fields
from typing import ClassVar

import numpy as np

from .errors import ParameterError

__all__ = ["RobotParams"]


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of the planar two-link (RR) arm.

    The defaults are the course's values (MCEN90028, 2020). Make variants with
    :func:`dataclasses.replace`, e.g. the plant whose first link is 0.5 % longer.

    Parameters
    ----------
    L1, L2 : float
        Link lengths (m), > 0.
    m1, m2 : float
        Link masses (kg), > 0.
    rc1, rc2 : float
        Centre-of-mass distance from the link's proximal joint (m), ``0 <= rc <= L``.
    I1, I2 : float
        Moments of inertia about the centres of mass (kg m^2), >= 0.
    g : float
        Gravity (m/s^2), >= 0, acting along -Y0.
    friction : float
        Viscous friction coefficient of both joints (N m s/rad), >= 0.
    q1_limits, q2_limits : tuple of float
        Joint limits (rad) as ``(lower, upper)`` with ``lower < upper``.

    Raises
    ------
    ParameterError
        If a value is non-finite or non-physical; the message names the field.

    Examples
    --------
    >>> from dataclasses import replace
    >>> p = RobotParams()
    >>> p.L1, p.m2, round(p.q2_limits[1], 4)
    (1.0, 1.0, 1.5708)
    >>> replace(p, L1=1.005).L1
    1.005
    >>> RobotParams(m1=-1)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: m1 must be a finite number > 0 (kg), got -1
    """

    L1: float = 1.0
    L2: float = 0.6
    m1: float = 2.0
    m2: float = 1.0
    rc1: float = 0.5
    rc2: float = 0.3
    I1: float = 0.5
    I2: float = 0.3
    g: float = 9.8
    friction: float = 0.1
    q1_limits: tuple[float, float] = (-math.pi / 3, math.pi / 3)
    q2_limits: tuple[float, float] = (-math.pi / 2, math.pi / 2)

    #: Each field's unit and meaning (read by the error messages and :func:`twolink.tables.parameter_table`).
    UNITS_AND_MEANINGS: ClassVar[dict[str, tuple[str, str]]] = {
        "L1": ("m", "length of link 1 (joint 1 to joint 2)"),
        "L2": ("m", "length of link 2 (joint 2 to end-effector)"),
        "m1": ("kg", "mass of link 1"),
        "m2": ("kg", "mass of link 2"),
        "rc1": ("m", "distance of link 1's centre of mass from joint 1, along the link"),
        "rc2": ("m", "distance of link 2's centre of mass from joint 2, along the link"),
        "I1": ("kg m^2", "moment of inertia of link 1 about its centre of mass (z axis)"),
        "I2": ("kg m^2", "moment of inertia of link 2 about its centre of mass (z axis)"),
        "g": ("m/s^2", "gravitational acceleration, acting along -Y0"),
        "friction": ("N m s/rad", "viscous friction coefficient of each joint"),
        "q1_limits": ("rad", "joint 1 limits (lower, upper), used from Chapter 3 on"),
        "q2_limits": ("rad", "joint 2 limits (lower, upper), used from Chapter 3 on"),
    }

    def __post_init__(self) -> None:
        numbers = [f for f in fields(self) if not f.name.endswith("_limits")]  # L1 to friction; the limits below
        for f in numbers:
            v, positive = getattr(self, f.name), f.name in ("L1", "L2", "m1", "m2")
            ok = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
            if not (ok and math.isfinite(v) and (v > 0 if positive else v >= 0)):
                rel = "> 0" if positive else ">= 0"
                raise ParameterError(f"{f.name} must be a finite number {rel} ({self.UNITS_AND_MEANINGS[f.name][0]}), got {v!r}")
            object.__setattr__(self, f.name, float(v))
        for rc, L in (("rc1", "L1"), ("rc2", "L2")):
            if getattr(self, rc) > getattr(self, L):
                raise ParameterError(
                    f"{rc} must lie on its link, 0 <= {rc} <= {L} = {getattr(self, L)} m, got {getattr(self, rc)!r}"
                )
        for name in ("q1_limits", "q2_limits"):
            lim = getattr(self, name)
            try:
                lo, hi = (float(v) for v in lim)
            except (TypeError, ValueError):
                raise ParameterError(f"{name} must be a pair (lower, upper) in rad, got {lim!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterError(f"{name} must be finite with lower < upper (rad), got {lim!r}")
            object.__setattr__(self, name, (lo, hi))

    def as_array(self) -> np.ndarray:
        """Pack the parameters into the flat float array the compiled kernels use.

        Order: ``L1 L2 m1 m2 rc1 rc2 I1 I2 g friction q1lo q1hi q2lo q2hi``.

        Examples
        --------
        >>> RobotParams().as_array()[:4]
        array([1. , 0.6, 2. , 1. ])
        """
        return np.hstack(astuple(self)).astype(float)  # the limits' pairs flattened in place

    @property
    def limits(self) -> np.ndarray:
        """Joint limits as a ``(2, 2)`` array ``[[q1lo, q1hi], [q2lo, q2hi]]`` (rad)."""
        return np.array([self.q1_limits, self.q2_limits], dtype=float)
