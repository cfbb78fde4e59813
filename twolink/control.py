"""Controllers of the course: the joint-space PID on velocity error (Chapter 2).

The PID itself runs inside the compiled loop of :mod:`twolink._core`; the classes here
hold its configuration and are what :func:`twolink.sim.simulate` accepts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .params import RobotParams

__all__ = ["PIDGains", "JointPID", "REPORT_GAINS_WITH_G", "REPORT_GAINS_MODEL_FREE", "zero_torque", "gravity_compensation"]


def _pair(value, name: str, nonneg: bool = True) -> tuple[float, float]:
    try:
        a = tuple(float(v) for v in np.broadcast_to(np.asarray(value, dtype=float), (2,)))
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number or a pair (joint 1, joint 2), got {value!r}") from None
    if not all(math.isfinite(v) and (v >= 0 or not nonneg) for v in a):
        raise ParameterError(f"{name} must be finite and >= 0 for each joint, got {value!r}")
    return a


@dataclass(frozen=True)
class PIDGains:
    """Per-joint PID gains on the joint-velocity error.

    Parameters
    ----------
    Kp : float or pair of float
        Multiplies the velocity error (N m s/rad).
    Ki : float or pair of float
        Multiplies its integral, the position error (N m/rad).
    Kd : float or pair of float
        Multiplies its derivative (N m s^2/rad).

    Each is a pair (joint 1, joint 2) or one number for both, finite and >= 0.

    Examples
    --------
    >>> PIDGains(Kp=(200, 37.5)).Ki
    (0.0, 0.0)
    >>> PIDGains(Kp=-1)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: Kp must be finite and >= 0 for each joint, got -1
    """

    Kp: tuple[float, float] = (0.0, 0.0)
    Ki: tuple[float, float] = (0.0, 0.0)
    Kd: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("Kp", "Ki", "Kd"):
            object.__setattr__(self, name, _pair(getattr(self, name), name))

    def as_array(self) -> np.ndarray:
        """Gains as a ``(3, 2)`` array, rows Kp, Ki, Kd."""
        return np.array([self.Kp, self.Ki, self.Kd], dtype=float)


#: The report's gains with gravity feed-forward (its eq. 21).
REPORT_GAINS_WITH_G = PIDGains(Kp=(200.0, 37.5), Ki=(0.5, 0.1), Kd=(0.125, 0.005))
#: The report's model-free gains (its eq. 22).
REPORT_GAINS_MODEL_FREE = PIDGains(Kp=(200.0, 37.5), Ki=(25.0, 5.0), Kd=(0.01, 0.0025))


@dataclass(frozen=True)
class JointPID:
    """Joint-space PID on velocity error, optionally with gravity feed-forward.

    Parameters
    ----------
    gains : PIDGains
    gravity_compensation : bool or pair of bool
        Add the model's :math:`G(q)` to the PID output ("with G"); ``False`` is "model-free".
    model : RobotParams, optional
        The model used for :math:`G(q)`; default: the simulated plant's parameters.
    enabled : pair of bool
        A disabled joint gets zero torque (the report's "controller of the other joint off").

    Examples
    --------
    >>> JointPID(REPORT_GAINS_WITH_G).feedforward_flags()
    array([1., 1.])
    """

    gains: PIDGains = PIDGains()
    gravity_compensation: bool | tuple[bool, bool] = True
    model: RobotParams | None = None
    enabled: tuple[bool, bool] = (True, True)

    def __post_init__(self) -> None:
        if not isinstance(self.gains, PIDGains):
            raise ParameterError(f"gains must be a PIDGains, got {type(self.gains).__name__}")
        if self.model is not None and not isinstance(self.model, RobotParams):
            raise ParameterError(f"model must be a RobotParams or None, got {type(self.model).__name__}")
        gc = self.gravity_compensation
        gc = (bool(gc), bool(gc)) if isinstance(gc, (bool, np.bool_)) else tuple(bool(v) for v in gc)
        en = tuple(bool(v) for v in self.enabled)
        if len(gc) != 2 or len(en) != 2:
            raise ParameterError("gravity_compensation and enabled must be a bool or a pair of bools")
        object.__setattr__(self, "gravity_compensation", gc)
        object.__setattr__(self, "enabled", en)

    def gain_array(self) -> np.ndarray:
        """``(3, 2)`` gains with disabled joints zeroed."""
        return self.gains.as_array() * np.array(self.enabled, dtype=float)

    def feedforward_flags(self) -> np.ndarray:
        """1.0 for each joint that adds the gravity feed-forward, else 0.0."""
        return np.array([g and e for g, e in zip(self.gravity_compensation, self.enabled)], dtype=float)


def zero_torque() -> JointPID:
    """The Task 1 "controller" that applies no torque at all.

    Examples
    --------
    >>> zero_torque().gain_array().sum()
    np.float64(0.0)
    """
    return JointPID(PIDGains(), gravity_compensation=False)


def gravity_compensation(model: RobotParams | None = None) -> JointPID:
    """The Task 1 feed-forward :math:`\\tau = G(q)` of ``model``, evaluated every controller step and held.

    Parameters
    ----------
    model : RobotParams, optional
        The model whose :math:`G(q)` is applied (default: the simulated robot's own).

    Examples
    --------
    >>> gravity_compensation().feedforward_flags()
    array([1., 1.])
    """
    return JointPID(PIDGains(), gravity_compensation=True, model=model)
