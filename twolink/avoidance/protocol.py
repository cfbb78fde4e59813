"""The strategy protocol: what a strategy sees every robot period, and what it may answer.

A *strategy* is any object with a method ``command(obs)``. Every robot period (10 ms) the runner
(:func:`~twolink.avoidance.runner.run_avoidance`) builds an :class:`Observation` and, unless a
fail-safe has stopped the arm, asks ``strategy.command(obs)``. The answer is one of

* a task velocity ``(vx, vy)`` (m/s), e.g. ``obs.v_nominal`` to ignore the obstacle;
* :class:`Stop` ``(reason)``: hold the arm where it is to the end of the run;
* :class:`NewReference` ``(reference)``: follow this task-space reference from now on (the
  task-space PI's command for it is applied this period).

The fail-safe layer bounds the commanded speed (``FailsafeOptions.max_speed``, 2 m/s): a faster
velocity is scaled down to it and counted in the result's ``clamped``. A non-finite or malformed
answer, and any exception the strategy raises, stop the run with a
:class:`~twolink.errors.StrategyError` that names the strategy and the time (for an exception:
also the observation, and the original exception as its ``__cause__``).

Optional members, read if present: ``name`` (str, for tables), ``reset(setup)`` (called with the
:class:`Setup` at the start of every run: clear any state there), and ``joint_barrier`` (a rate
:math:`\\gamma` in 1/s: the runner then lets the joints approach their limits no faster than
:math:`\\gamma` times the distance left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import StrategyError
from ..params import RobotParams

__all__ = ["Setup", "Observation", "Stop", "NewReference", "Nominal", "StrategyError", "as_strategy", "strategy_name"]


@dataclass(frozen=True)
class Setup:
    """What a strategy may know before the run starts (passed to its optional ``reset``).

    Attributes
    ----------
    params : RobotParams
    path : callable
        The nominal task-space reference ``path(t) -> (position, velocity)``.
    goal : ndarray, shape (2,)
        Its end point (m).
    t_path : float
        When the path arrives at the goal (s).
    period : float
        Robot period (s).
    dead_zone : float
        Radius of the dead zone, eq. 32 (m).

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> s = Setup(RobotParams(), TRAJECTORY_A, np.array([1.485, 0.041]), 5.0, 0.01, 1.166)
    >>> s.t_path
    5.0
    """

    params: RobotParams
    path: object
    goal: np.ndarray
    t_path: float
    period: float
    dead_zone: float


@dataclass(slots=True)
class Observation:
    """What a strategy sees at one robot instant (read it, do not change it).

    Attributes
    ----------
    t : float
        Time (s).
    k : int
        Robot period index.
    q, qd : (float, float)
        Joint angles (rad) and velocities (rad/s).
    x, y : float
        End-effector position (m).
    d, theta : float or None
        The sensor reading (m, rad); both None when nothing is in range.
    elbow : (float, float)
        Elbow position (m).
    speed : float
        End-effector speed (m/s).
    jacobian : (float, float, float, float)
        :math:`J` entries ``(j00, j01, j10, j11)`` (m/rad).
    x_ref, y_ref, vx_ref, vy_ref : float
        The current task-space reference and its velocity.
    v_nominal : (float, float)
        The task-space PI's command (eq. 29) for the current reference (m/s).
    map : ObstacleMap
        Every reading so far (:attr:`points`, :attr:`normals`, free discs).
    estimate : Estimate
        The current obstacle estimate (working circle and accepted fit).
    reference : callable
        The reference being followed (the path, or the last :class:`NewReference`).
    setup : Setup

    Examples
    --------
    See :func:`~twolink.avoidance.runner.run_avoidance`; a strategy that ignores the obstacle:

    >>> class Straight:
    ...     def command(self, obs):
    ...         return obs.v_nominal
    """

    t: float
    k: int
    q: tuple
    qd: tuple
    x: float
    y: float
    d: float | None
    theta: float | None
    elbow: tuple
    speed: float
    jacobian: tuple
    x_ref: float
    y_ref: float
    vx_ref: float
    vy_ref: float
    v_nominal: tuple
    map: object
    estimate: object
    reference: object
    setup: Setup

    @property
    def points(self) -> np.ndarray:
        """The points mapped so far, shape (m, 2) (m)."""
        return self.map.points

    @property
    def normals(self) -> np.ndarray:
        """Their reading directions (unit vectors), shape (m, 2)."""
        return self.map.normals


@dataclass(frozen=True)
class Stop:
    """A strategy's answer: stop and hold here, for ``reason``.

    Attributes
    ----------
    reason : str
        Kept in the result's ``stop_reason``.

    Examples
    --------
    >>> Stop("no feasible detour").reason
    'no feasible detour'
    """

    reason: str


@dataclass(frozen=True)
class NewReference:
    """A strategy's answer: follow ``reference(t) -> (position, velocity)`` from now on.

    Attributes
    ----------
    reference : callable
        Vectorised over t, e.g. a :class:`~twolink.trajectory.CubicTrajectory`.
    detour : object, optional
        What the strategy planned (kept in the result, e.g. a
        :class:`~twolink.avoidance.replan.Detour`).

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> NewReference(TRAJECTORY_A).detour is None
    True
    """

    reference: object
    detour: object = None


class Nominal:
    """The strategy that ignores the obstacle: it always returns ``obs.v_nominal``.

    Only the fail-safes protect it; the tests use it to show that they do.

    Examples
    --------
    >>> Nominal().name
    'nominal'
    """

    name = "nominal"

    def command(self, obs):
        """Return the task-space PI's command unchanged.

        Parameters
        ----------
        obs : Observation
        """
        return obs.v_nominal


def strategy_name(strategy) -> str:
    """The strategy's ``name`` (its class name if it has none).

    Parameters
    ----------
    strategy : str or object

    Examples
    --------
    >>> strategy_name("replan"), strategy_name(Nominal())
    ('replan', 'nominal')
    """
    if isinstance(strategy, str):
        return strategy
    return str(getattr(strategy, "name", type(strategy).__name__))


def as_strategy(strategy, protocol):
    """A strategy object for ``strategy``: ``"replan"``, ``"reactive"`` (built with ``protocol``'s options) or an object with ``command``.

    Parameters
    ----------
    strategy : str or object
    protocol : Protocol

    Examples
    --------
    >>> from twolink.avoidance import BOOK_PROTOCOL
    >>> type(as_strategy("reactive", BOOK_PROTOCOL)).__name__
    'Reactive'
    >>> as_strategy(42, BOOK_PROTOCOL)
    Traceback (most recent call last):
    ...
    twolink.errors.StrategyError: strategy must be 'replan', 'reactive' or an object with a method command(obs); got int
    """
    if isinstance(strategy, str):
        from .reactive import Reactive
        from .replan import Replan

        if strategy == "replan":
            return Replan(protocol.replan)
        if strategy == "reactive":
            return Reactive(protocol.reactive)
        raise StrategyError(f"strategy must be 'replan', 'reactive' or an object with a method command(obs); got {strategy!r}")
    if not callable(getattr(strategy, "command", None)):
        raise StrategyError(
            f"strategy must be 'replan', 'reactive' or an object with a method command(obs); got {type(strategy).__name__}"
        )
    return strategy


def velocity_of(answer, name: str, t: float = math.nan) -> tuple[float, float]:
    """Check that a strategy's answer is a finite task velocity ``(vx, vy)``; return it as floats.

    Raises
    ------
    StrategyError
        If it is not a pair of numbers, or not finite (at time ``t``, s).
    """
    at = "" if math.isnan(t) else f" at t = {t:.4g} s"
    try:
        vx, vy = answer
        vx, vy = float(vx), float(vy)
    except (TypeError, ValueError):
        raise StrategyError(
            f"strategy {name!r}: command(obs) must return (vx, vy) in m/s, Stop(reason) or NewReference(reference); "
            f"got {type(answer).__name__} {answer!r:.60}{at}",
            name,
            t,
        ) from None
    if not (math.isfinite(vx) and math.isfinite(vy)):
        raise StrategyError(f"strategy {name!r}: command(obs) returned a non-finite velocity ({vx!r}, {vy!r}){at}", name, t)
    return vx, vy
