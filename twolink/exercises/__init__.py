"""Exercises with automatic checks.

Each exercise has an id (``"1.2"`` = chapter 1, exercise 2), a reference solution computed
with :mod:`twolink` for the current :class:`~twolink.RobotParams` defaults, and a tolerance.
In a notebook the reader writes ``check("1.2", answer)``: it prints whether the answer is
right (with a hint that says what is off) and returns ``True``/``False``.

Two kinds of exercise:

* **numeric**: the answer is a number, an array, a bool or a string; it is compared with
  the reference value;
* **code**: the answer is a *function* with the signature the exercise states
  (:attr:`Exercise.signature`). :func:`check` calls it and the package's reference on
  random inputs (:attr:`Exercise.cases`, seeded) and reports the first input where they
  differ.

The chapters' exercise cells follow nbgrader's conventions: the teacher's code sits between
``### BEGIN SOLUTION`` and ``### END SOLUTION``, so that the student edition
(``make student``) can blank it; a blank leaves ``None`` (numeric) or a function that
returns ``None`` (code), and :func:`check` then says "not yet".

The test suite runs every check against its solution (must pass), a plausible wrong answer
(must fail) and answers of the wrong type (must fail with a message naming the type).
"""

from . import ch1, ch2, ch3, ch4, ch5  # noqa: F401  (importing a chapter's module registers its exercises)
from ._base import EXERCISES, Exercise, check, register, solution, verdict

__all__ = ["Exercise", "EXERCISES", "register", "check", "solution", "verdict"]
