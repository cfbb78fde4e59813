"""The controllers' settings: joint PID gains, the joint controller's contract, task-space PI gains.

Everything here is data or a declaration; nothing runs a loop. The joint loop
(:class:`twolink.sim.JointLoop`) runs a :class:`JointPID` in its compiled kernel, and any other
object that follows :class:`JointController` in Python around the same plant step. The task-space
loop (:mod:`twolink.taskspace`) takes :class:`TaskPIGains`. The tuning rules that produce gains
live above, in :mod:`twolink.control`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ._validate import conform, instance_of, nonneg_pair
from .errors import ParameterError
from .params import RobotParams

__all__ = [
    "PIDGains",
    "REPORT_GAINS_WITH_G",
    "REPORT_GAINS_MODEL_FREE",
    "JointPID",
    "gravity_compensation",
    "original_code_gains",
    "JointController",
    "check_joint_controller",
    "TaskPIGains",
    "REPORT_TASK_GAINS_WITH_G",
    "REPORT_TASK_GAINS_MODEL_FREE",
]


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
            object.__setattr__(self, name, nonneg_pair(getattr(self, name), name))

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
    >>> JointPID(REPORT_GAINS_WITH_G).gravity_compensation, JointPID(REPORT_GAINS_WITH_G, False).gravity_compensation
    ((True, True), (False, False))
    """

    gains: PIDGains = PIDGains()
    gravity_compensation: bool | tuple[bool, bool] = True
    model: RobotParams | None = None
    enabled: tuple[bool, bool] = (True, True)

    def __post_init__(self) -> None:
        instance_of(self.gains, PIDGains, "gains")
        if self.model is not None and not isinstance(self.model, RobotParams):
            raise ParameterError(f"model must be a RobotParams or None, got {type(self.model).__name__}")
        gc = self.gravity_compensation
        gc = (bool(gc), bool(gc)) if isinstance(gc, (bool, np.bool_)) else tuple(bool(v) for v in gc)
        en = tuple(bool(v) for v in self.enabled)
        if len(gc) != 2 or len(en) != 2:
            raise ParameterError("gravity_compensation and enabled must be a bool or a pair of bools")
        object.__setattr__(self, "gravity_compensation", gc)
        object.__setattr__(self, "enabled", en)


def gravity_compensation(model: RobotParams | None = None) -> JointPID:
    """The Task 1 feed-forward :math:`\\tau = G(q)` of ``model``, evaluated every controller step and held.

    Parameters
    ----------
    model : RobotParams, optional
        The model whose :math:`G(q)` is applied (default: the simulated robot's own).

    Examples
    --------
    >>> pid = gravity_compensation()
    >>> pid.gravity_compensation, pid.gains == PIDGains()
    ((True, True), True)
    """
    return JointPID(PIDGains(), gravity_compensation=True, model=model)


def original_code_gains(gains: PIDGains) -> PIDGains:
    """Gains that reproduce the original code's PID, whose "integral" sums the *derivative* of the error.

    The original accumulated ``(de/dt) * dt`` instead of ``e * dt``; that sum telescopes back to
    ``e_k - e_0``, so its "Ki" only adds to Kp (exactly, when the run starts with zero velocity
    error, as every run from rest does). Simulating ``original_code_gains(g)`` with the corrected
    controller is therefore the same as simulating ``g`` with the original one.

    Parameters
    ----------
    gains : PIDGains
        The gains as written in the original code.

    Returns
    -------
    PIDGains
        ``Kp + Ki`` as the proportional gain, no integral gain, the same ``Kd``.

    Examples
    --------
    >>> original_code_gains(REPORT_GAINS_MODEL_FREE)
    PIDGains(Kp=(225.0, 42.5), Ki=(0.0, 0.0), Kd=(0.01, 0.0025))
    """
    instance_of(gains, PIDGains, "gains")
    return PIDGains(Kp=tuple(p + i for p, i in zip(gains.Kp, gains.Ki)), Ki=(0.0, 0.0), Kd=gains.Kd)


@runtime_checkable
class JointController(Protocol):
    r"""The joint controller's contract: ``torque(t, q, qd, q_ref, qd_ref) -> (tau1, tau2)``, and optionally ``reset()``.

    **Members.** Required: :meth:`torque`. Optional: ``reset()``, without arguments; if the
    controller has it, the loop calls it once before the first step (so one object can serve
    several runs). The loop checks an object against these members once, when it is built
    (:func:`check_joint_controller`); a method whose name is close to a declared one
    (``torq``, ``resett``, ``rest``) is refused with "did you mean". A controller's own data
    (``self.torques = []``, a history) is left alone.

    **When it is called.** The loop calls :meth:`torque` once at every controller step
    :math:`t_k = k\,dt` (default 1 ms), with the state at :math:`t_k` and the references of the
    current robot period (sampled at its start :math:`t_n = n\,\text{hold}` and held). The torque
    returned at the *first* step of each robot period is applied to the plant for the whole
    period (the 10 ms zero-order hold of the course); the outputs of the other
    ``hold/dt - 1`` calls are not applied. Those calls let a controller update its internal
    state at the controller rate: the course's PID sums and differences its velocity error
    every ``dt``. :func:`twolink._core.run_periods` is exactly this schedule for the
    :class:`JointPID` (its compiled implementation); :class:`twolink.sim.JointLoop` runs any
    other controller on the same schedule in Python.

    A controller must return two finite torques (N m): a tuple, list or array of shape (2,).
    Anything else raises :class:`~twolink.errors.ShapeError`, saying what came back and when.

    Parameters
    ----------
    t : float
        Time of the controller step (s).
    q, qd : ndarray, shape (2,)
        Joint angles (rad) and velocities (rad/s) at ``t`` (copies: changing them changes nothing).
    q_ref : ndarray, shape (2,), or None
        The joint position reference of the robot period; ``None`` when the loop has only a
        velocity reference (the task-space loops of Chapters 4-5).
    qd_ref : ndarray, shape (2,)
        The joint velocity reference of the robot period (rad/s).

    Examples
    --------
    A PD controller on position, with gravity compensation, written as a plain class
    (:func:`twolink.sim.simulate` runs it):

    >>> from twolink.dynamics import gravity
    >>> class PD:
    ...     def torque(self, t, q, qd, q_ref, qd_ref):
    ...         return 400.0 * (q_ref - q) + 40.0 * (qd_ref - qd) + gravity(q)
    >>> isinstance(PD(), JointController)
    True

    A member whose name is close to a declared one is refused when a loop is built:

    >>> from twolink.sim import JointLoop
    >>> class Misspelt(PD):
    ...     def rest(self):
    ...         pass
    >>> JointLoop(Misspelt(), (0.0, 0.0))
    Traceback (most recent call last):
    ...
    twolink.errors.ContractError: JointController Misspelt has a member 'rest': did you mean 'reset'?
    (declared members: torque, reset)
    """

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, q_ref: np.ndarray | None, qd_ref: np.ndarray):
        """The joint torques (N m) to apply: a pair ``(tau1, tau2)``."""
        ...


def check_joint_controller(controller) -> frozenset[str]:
    """Check ``controller`` once against :class:`JointController`; return the optional members it has.

    :class:`twolink.sim.JointLoop` calls this once, when the loop is built, for any controller
    that is not a :class:`JointPID`; the loop then calls exactly the members returned.

    Parameters
    ----------
    controller : object
        The candidate joint controller.

    Returns
    -------
    frozenset of str
        The optional members it has (``{"reset"}`` or empty).

    Raises
    ------
    ContractError
        If ``torque`` is missing or not a method, or a member's name is close to a declared one.

    Examples
    --------
    >>> class Misspelt:
    ...     def torque(self, t, q, qd, q_ref, qd_ref):
    ...         return (0.0, 0.0)
    ...     def rest(self):
    ...         pass
    >>> check_joint_controller(Misspelt())
    Traceback (most recent call last):
    ...
    twolink.errors.ContractError: JointController Misspelt has a member 'rest': did you mean 'reset'? \
(declared members: torque, reset)
    """
    return conform(controller, "JointController", ("torque",), ("reset",))


@dataclass(frozen=True)
class TaskPIGains:
    """Task-space PI gains per axis (the report's eq. 29).

    Parameters
    ----------
    Kp : pair of float
        ``(K_Px, K_Py)`` (1/s), >= 0.
    Ki : pair of float
        ``(K_Ix, K_Iy)`` (1/s^2), >= 0.

    Examples
    --------
    >>> REPORT_TASK_GAINS_WITH_G.Kp
    (1.0, 0.5)
    >>> TaskPIGains(Kp=(2, 1)).Kp, TaskPIGains(Kp=(2, 1)).Ki
    ((2.0, 1.0), (0.0, 0.0))
    """

    Kp: tuple[float, float] = (0.0, 0.0)
    Ki: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("Kp", "Ki"):
            object.__setattr__(self, name, nonneg_pair(getattr(self, name), name, per="axis"))


#: The report's task-space gains with gravity compensation in the joint loop (its eq. 30).
REPORT_TASK_GAINS_WITH_G = TaskPIGains(Kp=(1.0, 0.5), Ki=(0.02, 0.01))
#: The report's task-space gains with the model-free joint loop (its eq. 31).
REPORT_TASK_GAINS_MODEL_FREE = TaskPIGains(Kp=(50.0, 25.0), Ki=(1.0, 0.5))
