"""What the avoidance modules share among themselves and no chapter imports: the report's three cases,
the re-planner's :class:`Detour` (the object a re-planning run keeps in ``AvoidanceResult.detour``) and
the cache of what is computed once per arm and path (:func:`cached`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..trajectory import CubicTrajectory

#: The report's three cases, in the order the tables list them.
CASES = ("clear", "avoidable", "no checked detour")

_CACHE: dict = {}


def cached(kind: str, p, path, make):
    """``make()``, computed once per ``kind``, arm and path object (the cache holds the path, so its id stays its own).

    At most 64 entries are kept: past that the cache starts again.

    Examples
    --------
    >>> from twolink.params import RobotParams
    >>> path, made = object(), []
    >>> [cached("demo", RobotParams(), path, lambda: made.append(1) or len(made)) for _ in range(2)], made
    ([1, 1], [1])
    """
    key = (kind, p, id(path))
    if key not in _CACHE or _CACHE[key][0] is not path:
        if len(_CACHE) >= 64:
            _CACHE.clear()
        _CACHE[key] = (path, make())
    return _CACHE[key][1]


@dataclass(frozen=True)
class Detour:
    """A re-planned reference: the cubic through the via point, and what was checked.

    Attributes
    ----------
    trajectory : CubicTrajectory
        From the re-planning time through ``via`` to the goal.
    via : ndarray, shape (2,)
        The via point D (m).
    side : str
        ``"right"`` or ``"left"`` of the direction of travel.
    margin : float
        The margin (m) the via point was built with.
    clearance : float
        Smallest planned-arm clearance to the circle planned around (m).

    Examples
    --------
    >>> from twolink.avoidance import Circle, plan_detour
    >>> det = plan_detour(0.0, (0.71, 1.08), (0.0, 0.0), Circle(1.41, 0.43, 0.15), (1.485, 0.041), 5.0)
    >>> det.trajectory.t_end, det.margin
    (5.0, 0.05)
    """

    trajectory: CubicTrajectory
    via: np.ndarray
    side: str
    margin: float
    clearance: float
