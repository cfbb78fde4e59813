"""What a hidden test is: :class:`Item`, and :func:`random_arm` for "another arm than the notebook's".

An item is one line of the grade sheet. It is one of three kinds:

* a **code item** (``function``, ``cases``, ``expected``): the grader calls the student's function on
  each argument tuple of ``cases(rng)`` and compares its result with ``expected(*args)``, which runs in
  the grader's own process;
* a **value item** (``variable``, ``expected``): the value the notebook leaves in ``variable`` after
  running, compared with ``expected(arm)``, ``arm`` the :class:`~twolink.RobotParams` the notebook ran with (its
  owner's arm with a roster, else the course's);
* a **manual item** (``manual_cell``): the answer cell with that nbgrader ``grade_id``; its text goes to
  the feedback page and the instructor marks it (its ``points`` cell in ``grades.csv`` stays empty).

Results are compared by the package's one comparison (:func:`twolink.exercises._compare.mismatch`, which the
formative checks use too): ``np.allclose(got, expected, atol, rtol)`` (arrays and numbers), field by field
(dataclasses), element by element (tuples and lists) or exactly (strings, booleans). A code item gives
its points only when every case passes and the student's function never called one of ``forbidden``
while it ran. ``forbidden`` is not written by hand: it is derived from the item's ``reference`` (by default
its ``expected``), :func:`twolink.exercises._watch.derive`: what the reference calls in the package,
transitively into the compiled kernels, every kernel that holds a copy of one of those
(``twolink._core.KERNELS``) and every kernel that calls a forbidden one from compiled code.

A code item may also **drive a run** (``drive``): the grader then calls ``drive(function, arm, *args)`` in its own
process for each case of ``cases(rng, arm)``, where ``function`` stands for the student's function (each of its calls
one watched call in the sandbox, as above; one that raises or cannot be graded raises an ``Exception`` in the
grader, one that calls a forbidden function or tampers ends the run) and ``arm`` is the notebook's arm; the result is
compared with ``expected(arm, *args)``, the teacher's run on the same arm and case.

A code item may also ask for its function **derived by hand** (``by_hand``, e.g. ``"A(q)"``, with
``cell_reference``): then the cells that derive it may not call the package either. Those cells are every code
cell from the first up to the one after which every such item's function is defined (the grader runs them under
the same watcher, :class:`twolink.exercises._watch.Watch`, non-strict, with ``cell_forbidden`` derived from
``cell_reference`` as ``forbidden`` is from ``reference``); a later cell that rebinds the function, or a global
name it or the notebook's own helpers it calls read, counts as one of them. A forbidden call there scores the item
0 with a note naming the cell and the function called.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from twolink.exercises._watch import PLUMBING, derive, dotted

from .arms import random_arm  # part of the item API: the other arms of the hidden tests

__all__ = ["Item", "ItemError", "random_arm"]


class ItemError(ValueError):
    """An item that is not exactly one of the three kinds, or has a bad field."""


@dataclass(frozen=True)
class Item:
    """One graded item (one row of ``grades.csv`` per student).

    Examples
    --------
    >>> Item("1.1", 2.0, "the answer", variable="x", expected=lambda arm: 1.0).kind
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
    variable: str | None = None
    manual_cell: str | None = None
    reference: Callable | tuple[Callable, ...] | None = None
    drive: Callable | None = None
    by_hand: str | None = None
    cell_reference: tuple[Callable, ...] | None = None
    forbidden: tuple[str, ...] = field(init=False, default=())
    cell_forbidden: tuple[str, ...] = field(init=False, default=())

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
        if self.reference is not None and kinds != ["code"]:
            raise ItemError(f"item {self.id!r}: only a code item has a reference (what its forbidden set is derived from)")
        if kinds == ["code"]:
            refs = self.reference if self.reference is not None else self.expected
            refs = refs if isinstance(refs, tuple) else (refs,)
            if not all(callable(r) for r in refs):
                raise ItemError(f"item {self.id!r}: reference must be a callable or a tuple of callables, got {refs!r}")
            object.__setattr__(self, "forbidden", forbidden_names(refs))
        if self.drive is not None and (kinds != ["code"] or not callable(self.drive)):
            raise ItemError(f"item {self.id!r}: only a code item drives a run, and drive must be callable")
        if (self.by_hand is None) != (self.cell_reference is None) or (self.by_hand is not None and kinds != ["code"]):
            raise ItemError(f"item {self.id!r}: a code item derived by hand gives both by_hand and cell_reference")
        if self.cell_reference is not None:
            if not (isinstance(self.cell_reference, tuple) and self.cell_reference and all(map(callable, self.cell_reference))):
                raise ItemError(f"item {self.id!r}: cell_reference must be a non-empty tuple of callables")
            object.__setattr__(self, "cell_forbidden", forbidden_names(self.cell_reference))

    @property
    def kind(self) -> str:
        """``"code"``, ``"value"`` or ``"manual"``."""
        return "code" if self.function else "value" if self.variable else "manual"


def forbidden_names(references: tuple) -> tuple[str, ...]:
    """The dotted names of what the references forbid (:func:`~twolink.exercises._watch.derive`), the package's only.

    Examples
    --------
    >>> from twolink import dynamics
    >>> names = forbidden_names((lambda q, p: dynamics.gravity(q, p),))
    >>> [n for n in names if n.startswith("twolink.dynamics")], "twolink._core.gravity_ff" in names
    (['twolink.dynamics.gravity'], True)
    """
    names = {dotted(f) for f in derive(references)}
    return tuple(sorted(n for n in names if n.startswith("twolink.") and not n.startswith((*PLUMBING, "twolink.exercises"))))
