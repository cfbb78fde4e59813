"""The instructor's reference solutions and plausible wrong answers of every exercise (``twolink.exercises``).

Not part of the ``twolink`` package or its wheel: a student who installs the package gets the
checks, not the answers. The tests (``tests/test_exercises.py``) run every check against
:data:`SOLUTIONS` (must say correct) and :data:`WRONG` (must not).

``SOLUTIONS[id]()`` and ``WRONG[id]()`` return the answer: a value, a function, or the object a
specification asks for. A code solution is written the way a student would, never by calling
the package's function for what the exercise asks.
"""

from __future__ import annotations

from . import ch1, ch2, ch3, ch4, ch5

SOLUTIONS: dict = {}
WRONG: dict = {}
for _m in (ch1, ch2, ch3, ch4, ch5):
    SOLUTIONS.update(_m.SOLUTIONS)
    WRONG.update(_m.WRONG)

__all__ = ["SOLUTIONS", "WRONG"]
