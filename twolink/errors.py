"""Exceptions raised by :mod:`twolink`.

Every error caused by bad input is a :class:`ValueError` subclass whose message says what
was wrong and what is allowed, so a notebook never carries a NaN forward silently.
"""

from __future__ import annotations

__all__ = [
    "TwolinkError",
    "ParameterError",
    "UnreachableError",
    "ShapeError",
    "SimulationDiverged",
    "RunTooLong",
    "StrategyError",
    "ContractError",
    "DegenerateFitError",
    "SingularJacobianError",
    "BestEffortWarning",
]


class TwolinkError(ValueError):
    """Base class of every error raised by :mod:`twolink` for bad input."""


class ParameterError(TwolinkError):
    """A robot or controller parameter is non-physical (negative mass, NaN, ...)."""


class ShapeError(TwolinkError):
    """An array argument has the wrong shape or contains non-finite values."""


class RunTooLong(ParameterError):
    """A run would keep more samples than a quarter of the machine's memory holds (raised before anything is allocated).

    Attributes
    ----------
    samples : int
        Samples the run asked for (controller steps, over all runs of a batch).
    limit : int
        The limit on this machine (a quarter of its memory, ``twolink._validate.check_samples``; the message states both).
    """

    def __init__(self, message: str, samples: int = 0, limit: int = 0):
        super().__init__(message)
        self.samples = samples
        self.limit = limit

    def __reduce__(self):  # keep the attributes through pickling (worker processes)
        return type(self), (str(self), self.samples, self.limit)


class UnreachableError(TwolinkError):
    """A task-space target lies outside the arm's reachable annulus.

    Attributes
    ----------
    distance : float
        Distance of the target from the base (m).
    excess : float
        How far outside the annulus the target is (m, positive).
    """

    def __init__(self, message: str, distance: float = float("nan"), excess: float = float("nan")):
        super().__init__(message)
        self.distance = distance
        self.excess = excess


class _AtTime(TwolinkError):
    """A failure at a time of a run: the message and ``time`` (s)."""

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time


class SimulationDiverged(_AtTime):
    """The simulated state became non-finite or absurdly large.

    Attributes
    ----------
    time : float
        Simulation time (s) at which the state was first found invalid.
    """


class ContractError(ParameterError):
    """An object given for an extension point lacks a declared member, or has a misspelt one.

    Raised once, before a run starts, by the check of the extension point's contract (the
    joint controller, the task-space controller, the avoidance strategy).
    """


class StrategyError(ParameterError):
    """An avoidance strategy is not usable, returned what its contract does not allow, or raised.

    When the strategy's own code raised, the error names the strategy, the time and the
    observation, and its ``__cause__`` is the original exception.

    Attributes
    ----------
    strategy : str or None
        The strategy's name, where known.
    time : float
        Simulation time (s) of the failing call (nan when not in a run).
    """

    def __init__(self, message: str, strategy: str | None = None, time: float = float("nan")):
        super().__init__(message)
        self.strategy = strategy
        self.time = time

    def __reduce__(self):
        return type(self), (str(self), self.strategy, self.time)


class DegenerateFitError(TwolinkError):
    """The points do not determine a circle (fewer than 3, coincident or collinear)."""


class SingularJacobianError(_AtTime):
    """The plain inverse :math:`J^{-1}` was asked for at a singular Jacobian (``sin q2 = 0``).

    Parameters
    ----------
    message : str
        What happened and what to do instead.
    time : float
        Simulation time (s) of the robot instant where it happened.

    Attributes
    ----------
    time : float
        As given.

    Examples
    --------
    >>> err = SingularJacobianError("singular Jacobian at t = 0 s", time=0.0)
    >>> isinstance(err, ValueError), err.time
    (True, 0.0)
    """


class BestEffortWarning(UserWarning):
    """What was asked is out of reach for this arm (a design goal, a start pose beyond a joint limit): the nearest that
    can be done is done instead, and the message says what and how close it came."""
