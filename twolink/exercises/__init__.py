"""Exercises with automatic checks, for practice.

Each exercise has an id (``"1.2"`` = chapter 1, exercise 2). In a notebook the reader writes
``check("1.2", answer)``: it prints one line, the verdict, and returns ``None`` (so a notebook cell
does not echo a stray ``True`` or ``False``). :func:`verdict` gives the same verdict as text, without
printing, and :func:`describe` says what an exercise asks for.

* A **blank** (``None``, a function that still returns ``None``, an answer of the wrong kind)
  gets "not yet" and what to write: the signature, what it returns, the units. No hint.
* A **wrong** answer gets what is off, the likely mistake when the check can tell (degrees for
  radians, a transposed matrix, the data of the wrong run), and a hint that points at the idea.
* A **code** exercise is answered with a function. It is called on random inputs, on the course's
  arm and on random other arms, and compared with the package's own result. A function that
  calls the package's function for what the exercise asks you to write is refused, with the
  name of that function: calls are watched while your function runs, and the names your
  function uses are looked up before it runs.
* Some exercises are **specifications** (gains to design, a strategy to write): the check runs
  your answer and says which part of the specification it misses.

No answer is a plain ``True``, ``1`` or ``"yes"``: every exercise asks for a computed quantity,
a function or an object. The reference solutions and the wrong answers the tests use are the
instructor's (``instructor/solutions`` in the book's repository), not part of this package.

The chapters' exercise cells follow nbgrader's conventions: the teacher's code sits between
``### BEGIN SOLUTION`` and ``### END SOLUTION``, which the student edition (``make student``)
replaces by ``# YOUR CODE HERE``.
"""

from . import ch1, ch2, ch3, ch4, ch5  # noqa: F401  (importing a chapter's module registers its exercises)
from ._base import check, describe, exercise_ids, verdict

__all__ = ["check", "verdict", "describe", "exercise_ids"]
