"""Exercises with automatic checks.

Each exercise has an id (``"1.2"`` = chapter 1, exercise 2), a reference solution computed
with :mod:`twolink` and a tolerance. In a notebook the reader writes ``check("1.2", answer)``:
it prints whether the answer is right (with a hint if not) and returns ``True``/``False``.
The test suite runs every check against its solution (must pass) and a wrong answer (must fail).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import replace as _replace

import numpy as np

__all__ = ["Exercise", "EXERCISES", "register", "check", "solution"]


@dataclass(frozen=True)
class Exercise:
    """One exercise with its reference solution.

    Parameters
    ----------
    id : str
        ``"chapter.number"``, e.g. ``"1.2"``.
    title : str
        Short description shown in the verdict.
    solution : callable
        ``solution()`` returns the reference answer (computed with twolink).
    atol, rtol : float
        Tolerances for numeric answers (``numpy.allclose``); booleans and strings must match exactly.
    hint : str
        Shown when an answer is wrong.
    wrong : callable, optional
        A plausible wrong answer, used by the tests to show the check can fail.

    Examples
    --------
    >>> ex = Exercise("0.1", "one plus one", lambda: 2.0)
    >>> ex.solution()
    2.0
    """

    id: str
    title: str
    solution: Callable[[], object]
    atol: float = 0.0
    rtol: float = 1e-3
    hint: str = ""
    wrong: Callable[[], object] | None = None  # a plausible wrong answer, used by the tests


EXERCISES: dict[str, Exercise] = {}


def register(ex: Exercise) -> Exercise:
    """Add ``ex`` to :data:`EXERCISES` (ids are unique).

    Parameters
    ----------
    ex : Exercise

    Examples
    --------
    >>> "1.1" in EXERCISES
    True
    """
    if ex.id in EXERCISES:
        raise ValueError(f"exercise {ex.id} is already registered")
    EXERCISES[ex.id] = ex
    return ex


def solution(ex_id: str):
    """The reference answer of exercise ``ex_id``.

    Parameters
    ----------
    ex_id : str

    Examples
    --------
    >>> solution("1.3")
    array([0.049, 0.   ])
    """
    return _get(ex_id).solution()


def _get(ex_id: str) -> Exercise:
    try:
        return EXERCISES[ex_id]
    except KeyError:
        raise ValueError(f"no exercise {ex_id!r}; known: {sorted(EXERCISES)}") from None


def check(ex_id: str, answer, *, quiet: bool = False) -> bool:
    """Check ``answer`` to exercise ``ex_id``; prints a verdict and returns whether it is right.

    Parameters
    ----------
    ex_id : str
        The exercise, e.g. ``"1.2"``.
    answer : object
        The reader's answer (number, array, bool or str as the exercise asks).
    quiet : bool
        Do not print the verdict.

    Examples
    --------
    >>> check("1.1", solution("1.1"))
    Exercise 1.1 (gravity torques at q = (45, 0) deg): correct.
    True
    >>> check("1.1", [0.0, 0.0], quiet=True)
    False
    """
    ex = _get(ex_id)
    ref = ex.solution()
    try:
        if isinstance(ref, (bool, str, np.bool_)):
            ok = answer == ref
        else:
            a = np.asarray(answer, dtype=float)
            ok = (
                a.shape == np.shape(ref)
                and bool(np.all(np.isfinite(a)))
                and bool(np.allclose(a, ref, atol=ex.atol, rtol=ex.rtol))
            )
    except (TypeError, ValueError):
        ok = False
    if not quiet:
        verdict = "correct." if ok else f"not yet. {ex.hint}".rstrip()
        print(f"Exercise {ex.id} ({ex.title}): {verdict}")
    return ok


# ---------------------------------------------------------------- Chapter 1
def _ch1_gravity():
    from .dynamics import gravity

    return gravity(np.radians([45.0, 0.0]))


def _ch1_friction_loss():
    from .dynamics import energy
    from .sim import simulate

    res = simulate((0.0, 0.0), 5.0)
    T, V = energy(res.q, res.qd)
    return float((T[0] + V[0]) - (T[-1] + V[-1]))


def _ch1_mismatch_torque():
    from .dynamics import gravity
    from .params import RobotParams

    p = RobotParams()
    return gravity([0.0, 0.0], _replace(p, L1=1.005)) - gravity([0.0, 0.0], p)


register(
    Exercise(
        "1.1",
        "gravity torques at q = (45, 0) deg",
        _ch1_gravity,
        atol=1e-3,
        hint="Use G1 = g (m1 rc1 + m2 L1) cos q1 + g m2 rc2 cos(q1 + q2), G2 = g m2 rc2 cos(q1 + q2), in N m.",
        wrong=lambda: np.array([22.54, 2.94]),
    )
)
register(
    Exercise(
        "1.2",
        "energy dissipated by friction in the 5 s free fall",
        _ch1_friction_loss,
        rtol=1e-3,
        hint="Simulate zero torque from rest at (0, 0) and compare T + V at the start and the end (J).",
        wrong=lambda: 0.0,
    )
)
register(
    Exercise(
        "1.3",
        "torque error of the gravity model when L1 is 0.5 % longer, at q = (0, 0)",
        _ch1_mismatch_torque,
        atol=1e-6,
        hint="G of the plant minus G of the model, in N m; only the m2 L1 term changes.",
        wrong=lambda: np.array([0.098, 0.0]),
    )
)
