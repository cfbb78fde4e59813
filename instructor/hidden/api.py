"""What a hidden test is: :class:`Item`, and :func:`random_arm` for "another arm than the notebook's".

An item is one line of the grade sheet. It is one of three kinds:

* a **code item** (``function``, ``cases``, ``expected``): the grader calls the student's function on
  each argument tuple of ``cases(rng)`` and compares its result with ``expected(*args)``, which runs in
  the grader's own process;
* a **value item** (``variable``, ``expected``): the value the notebook leaves in ``variable`` after
  running, compared with ``expected()``;
* a **manual item** (``manual_cell``): the answer cell with that nbgrader ``grade_id``; its text goes to
  the feedback page and the instructor marks it (its ``points`` cell in ``grades.csv`` stays empty).

Results are compared with ``np.allclose(got, expected, atol, rtol)`` (arrays and numbers), field by field
(dataclasses), element by element (tuples and lists) or exactly (strings, booleans). A code item gives
its points only when every case passes and the student's function never called one of ``forbidden``
(the package functions the item asks the student to write) while it ran.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import twolink

__all__ = ["Item", "ItemError", "random_arm"]


class ItemError(ValueError):
    """An item that is not exactly one of the three kinds, or has a bad field."""


@dataclass(frozen=True)
class Item:
    """One graded item (one row of ``grades.csv`` per student).

    Examples
    --------
    >>> Item("1.1", 2.0, "the answer", variable="x", expected=lambda: 1.0).kind
    'value'
    >>> Item("1.2", 1.0, "why", manual_cell="why-1-2").kind
    'manual'
    """

    id: str
    points: float
    describe: str
    function: str | None = None
    cases: Callable[[np.random.Generator], list[tuple]] | None = None
    expected: Callable[..., object] | None = None
    atol: float = 1e-9
    rtol: float = 1e-6
    forbidden: tuple[str, ...] = ()
    variable: str | None = None
    manual_cell: str | None = None

    def __post_init__(self):
        if not (isinstance(self.points, int | float) and self.points > 0):
            raise ItemError(f"item {self.id!r}: points must be a positive number, got {self.points!r}")
        kinds = [k for k, on in (("code", self.function), ("value", self.variable), ("manual", self.manual_cell)) if on]
        if len(kinds) != 1:
            raise ItemError(f"item {self.id!r}: give exactly one of function, variable or manual_cell (got {kinds or 'none'})")
        if kinds == ["code"] and (self.cases is None or self.expected is None):
            raise ItemError(f"item {self.id!r}: a code item needs cases and expected")
        if kinds == ["value"] and self.expected is None:
            raise ItemError(f"item {self.id!r}: a value item needs expected")
        if isinstance(self.forbidden, str) or not all(isinstance(f, str) and "." in f for f in self.forbidden):
            raise ItemError(f"item {self.id!r}: forbidden must be a tuple of dotted names, got {self.forbidden!r}")

    @property
    def kind(self) -> str:
        """``"code"``, ``"value"`` or ``"manual"``."""
        return "code" if self.function else "value" if self.variable else "manual"


def random_arm(rng: np.random.Generator) -> twolink.RobotParams:
    """A sensible arm other than the course's, drawn from ``rng`` (the ranges of ``tests/arms.py``).

    Lengths 0.8-1.2 m (forearm 0.45-0.85 of it), masses 1-4 and 0.4-2 kg, centres of mass at 0.3-0.7 of
    each link, inertias 0.05-0.9 m L^2, friction 0-0.3 N m s/rad, limits the course's +-20 deg.

    Examples
    --------
    >>> p = random_arm(np.random.default_rng(1))
    >>> 0.8 <= p.L1 <= 1.2 and p.L2 < p.L1 and p == random_arm(np.random.default_rng(1))
    True
    """
    u = lambda lo, hi: float(rng.uniform(lo, hi))  # noqa: E731
    L1 = round(u(0.8, 1.2), 3)
    L2 = round(L1 * u(0.45, 0.85), 3)
    m1, m2 = round(u(1.0, 4.0), 2), round(u(0.4, 2.0), 2)
    rc1, rc2 = round(L1 * u(0.3, 0.7), 3), round(L2 * u(0.3, 0.7), 3)
    I1, I2 = round(m1 * L1**2 * u(0.05, 0.9), 3), round(m2 * L2**2 * u(0.05, 0.9), 3)
    lim = [float(np.radians(round(u(lo, hi), 1))) for lo, hi in ((-80, -40), (40, 80), (-110, -80), (80, 110))]
    return twolink.RobotParams(
        L1=L1,
        L2=L2,
        m1=m1,
        m2=m2,
        rc1=rc1,
        rc2=rc2,
        I1=I1,
        I2=I2,
        friction=round(u(0.0, 0.3), 3),
        q1_limits=(lim[0], lim[1]),
        q2_limits=(lim[2], lim[3]),
    )
