"""Exceptions raised by :mod:`twolink`.

Every error caused by bad input is a :class:`ValueError` subclass whose message says what
was wrong and what is allowed, so a notebook never carries a NaN forward silently.
"""

from __future__ import annotations

__all__ = ["TwolinkError", "ParameterError", "UnreachableError", "ShapeError", "SimulationDiverged"]


class TwolinkError(ValueError):
    """Base class of every error raised by :mod:`twolink` for bad input."""


class ParameterError(TwolinkError):
    """A robot or controller parameter is non-physical (negative mass, NaN, ...)."""


class ShapeError(TwolinkError):
    """An array argument has the wrong shape or contains non-finite values."""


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


class SimulationDiverged(TwolinkError):
    """The simulated state became non-finite or absurdly large.

    Attributes
    ----------
    time : float
        Simulation time (s) at which the state was first found invalid.
    """

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time
