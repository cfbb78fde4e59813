"""Grading one notebook, and a whole folder of submissions, against the hidden item modules.

The order of events for one (student, notebook):

1. before any submission runs, :func:`make_plans` draws every code item's cases (from ``--seed`` and the
   item's id, the same for every student) and evaluates ``expected`` in the grader's process, a value item's
   once per arm the students have (:func:`plan`);
2. :class:`NotebookRun` starts a :class:`~grading.sandbox.Sandbox`, sends the code cells one by one
   (a cell that raises is noted and the next one runs; a cell that runs past ``cell_timeout`` is
   interrupted, and if it ignores the interrupt the process is killed and started again without it);
3. only then it sends the calls (code items) and asks for the variables (value items), compares the
   answers here, and scores each item; a call that hangs or kills the process fails its item, and the
   process is started again for the items left;
4. the notebook's ``timeout`` bounds the whole: items not reached in time get 0 and a note.

The notebook file is opened and parsed by :mod:`grading.submission` (a regular file of the student's
own, parsed in a sandbox); manual items are its answer cells (the cell with that nbgrader ``grade_id``). With a
roster, a notebook runs with its owner's arm: :func:`grade_notebook` writes that arm into the notebook's arm cell
before it runs (:func:`grading.student_arm.restate`) and notes when the submitted cell stated another arm.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from grading import codec, student_arm, submission
from grading.child import resolve
from grading.compare import mismatch, show
from grading.sandbox import OUTPUT_CAP, Confinement, Died, Sandbox
from twolink import RobotParams

COURSE_ARM = RobotParams()  # the arm of a notebook graded without a roster
DEFAULT_TIMEOUT = 600.0  # s of wall time per notebook (``--timeout``); the items not reached by then get 0 and a note
GRACE = 10.0  # seconds a cell or call gets to stop after the interrupt (a loaded machine may take seconds to schedule it)


@dataclass(frozen=True)
class Limits:
    """Per notebook: wall time (s), per cell and per call (s), the child's memory (MB), and its confinement."""

    timeout: float = DEFAULT_TIMEOUT
    cell_timeout: float = 120.0
    call_timeout: float = 60.0
    memory_mb: int = 4096
    confinement: Confinement = Confinement()


@dataclass
class Result:
    """One row of the grade sheet and its feedback (``points`` is None for a manual item)."""

    student: str
    notebook: str
    item: object
    points: float | None = 0.0
    notes: list[str] = field(default_factory=list)
    failing: str | None = None
    answer: str | None = None
    context: list[str] = field(default_factory=list)  # what happened to the notebook as a whole


@dataclass(frozen=True)
class Plan:
    """A code item's cases (argument tuples), their encodings and expected results; or a value item's."""

    args: list[tuple]
    encoded: list
    expected: list


def item_modules(folder: Path) -> list[Path]:
    """The item modules of ``folder``: the files named ``NN_<stem>.py`` (two digits, an underscore)."""
    return sorted(p for p in folder.glob("[0-9][0-9]_*.py") if p.is_file())


def load_items(folder: Path) -> dict[str, list]:
    """``{notebook stem: items}`` of every ``NN_*.py`` item module in ``folder`` (``api.py`` and helpers are not)."""
    found: dict[str, list] = {}
    for path in item_modules(folder):
        spec = importlib.util.spec_from_file_location(f"_hidden_items_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        items = list(module.ITEMS)
        ids = [i.id for i in items]
        if len(set(ids)) != len(ids):
            raise ValueError(f"{path.name}: item ids repeat: {ids}")
        found.setdefault(module.NOTEBOOK, []).extend(items)
    return found


def per_arm(item) -> bool:
    """Whether ``item``'s plan depends on the student's arm: a value item, or a code item that drives a run."""
    return item.kind == "value" or getattr(item, "drive", None) is not None


def plan(plans: dict, notebook: str, item, arm) -> Plan:
    """The plan of ``item`` for a notebook whose owner's arm is ``arm`` (code items: one plan for every arm)."""
    return plans[notebook, item.id, arm if per_arm(item) else None]


def make_plans(items_by_notebook: dict[str, list], seed: int, arms=(COURSE_ARM,)) -> dict[tuple, Plan]:
    """Every code item's inputs and expected results, and every value item's on each of ``arms`` (the students'),
    computed here before any submission runs; keyed ``(notebook, item id, arm)`` (arm None for a code item)."""
    plans = {}
    for notebook, items in items_by_notebook.items():
        for item in items:
            if item.kind == "code" and getattr(item, "drive", None) is not None:  # the run's cases and the teacher's run, per arm
                for arm in dict.fromkeys(arms):
                    rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(f"{notebook}/{item.id}".encode())]))
                    args = [tuple(a) for a in item.cases(rng, arm)]
                    if not args:
                        raise ValueError(f"item {item.id}: cases() returned no cases")
                    plans[notebook, item.id, arm] = Plan(
                        args, [codec.encode(a) for a in args], [item.expected(arm, *a) for a in args]
                    )
            elif item.kind == "code":
                rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(f"{notebook}/{item.id}".encode())]))
                args = [tuple(a) for a in item.cases(rng)]
                if not args:
                    raise ValueError(f"item {item.id}: cases() returned no cases")
                encoded = [codec.encode(a) for a in args]
                plans[notebook, item.id, None] = Plan(args, encoded, [item.expected(*a) for a in args])
            elif item.kind == "value":
                for arm in dict.fromkeys(arms):
                    plans[notebook, item.id, arm] = Plan([], [], [item.expected(arm)])
    return plans


@functools.cache
def watchable(dotted: str) -> bool:
    """Whether a forbidden name names a function of this ``twolink`` (items may name newer modules)."""
    try:
        resolve(dotted)
    except LookupError:
        return False
    return True


def unwatchable(items_by_notebook: dict[str, list]) -> list[str]:
    """The forbidden names of the items that name nothing here (the grader prints them; they are not watched)."""
    return sorted({f for items in items_by_notebook.values() for i in items for f in i.forbidden if not watchable(f)})


# The type each field of a child's answer must have (anything else is a malformed answer, scored as a dead process).
ANSWER_FIELDS = {
    "error": (str, type(None)),
    "forbidden": (list,),
    "intact": (bool,),
    "sandbox": (list,),
    "called": (str, type(None)),
    "watched": (bool,),
    "defined": (bool,),
    "rebound": (list,),
}


def malformed(answer) -> str | None:
    """What is wrong with an answer from the child, or None (fields of the wrong type; a forged line, say).

    Examples
    --------
    >>> malformed({"nonce": "ab", "error": None, "forbidden": [], "intact": True}) is None
    True
    >>> malformed({"nonce": "ab", "forbidden": "twolink", "intact": 1})
    'forbidden is a str, intact is a int'
    """
    if not isinstance(answer, dict):
        return f"the answer is a {type(answer).__name__}"
    wrong = [
        f"{k} is a {type(answer[k]).__name__}" for k, ok in ANSWER_FIELDS.items() if k in answer and not isinstance(answer[k], ok)
    ]
    for key in ("forbidden", "rebound"):
        if isinstance(answer.get(key), list) and not all(isinstance(f, str) for f in answer[key]):
            wrong.append(f"{key} holds a value that is not a name")
    return ", ".join(wrong) or None


def one_line(text: str, limit: int = 300) -> str:
    """The first non-blank line of a message, at most ``limit`` characters (a note on the feedback page)."""
    line = next((x.strip() for x in text.splitlines() if x.strip()), "") or "an error without a message"
    return line if len(line) <= limit else line[: limit - 3] + "..."


CASCADE = ("NameError",)  # errors of a cell that used what an earlier failing cell should have defined


def cell_notes(errors: dict[int, str]) -> list[str]:
    """One note per failing cell, in order; a NameError after an earlier failure counts under that failure.

    Examples
    --------
    >>> cell_notes({3: "ZeroDivisionError: division by zero", 5: "NameError: name 'x' is not defined",
    ...             6: "NameError: name 'y' is not defined"})
    ['cell 3 raised ZeroDivisionError: division by zero; 2 later cells then failed with NameError (cells 5, 6)']
    """
    groups: list[tuple[int, str, list[int]]] = []
    for index in sorted(errors):
        error = errors[index]
        if groups and error.startswith(CASCADE):
            groups[-1][2].append(index)
        else:
            groups.append((index, error, []))
    notes = []
    for index, error, later in groups:
        note = f"cell {index} raised {error}"
        if later:
            cells = ", ".join(map(str, later))
            note += f"; {len(later)} later cell{'s' if len(later) > 1 else ''} then failed with NameError (cell{'s' if len(later) > 1 else ''} {cells})"
        notes.append(note)
    return notes


def _cells(nb: submission.Notebook) -> list[tuple[int, str]]:
    """The code cells as (number as Jupyter shows it after "Run All", i.e. the ordinal among code cells, source)."""
    return list(nb.cells)


def manual_answer(nb: submission.Notebook, grade_id: str) -> str | None:
    """The source of the cell whose nbgrader ``grade_id`` is ``grade_id`` (None if there is none)."""
    return nb.answers.get(grade_id)


class Refused(BaseException):
    """A call in a driven run that ends it: the function is missing, called a forbidden function, tampered, hung or
    killed its process (``dead``). A ``BaseException``: the package code the run goes through does not catch it."""

    def __init__(self, why: str, dead: bool = False):
        super().__init__(why)
        self.dead = dead


class CallFailed(Exception):
    """The student's function raised, or returned what cannot be read, in one call of a driven run."""


class NotebookRun:
    """The grading of one notebook (see the module docstring)."""

    def __init__(self, nb, student: str, notebook: str, items: list, plans: dict, limits: Limits, package_dir: Path, arm=None):
        self.cells, self.items, self.plans, self.limits, self.package_dir = _cells(nb), items, plans, limits, package_dir
        self.notebook, self.arm = notebook, COURSE_ARM if arm is None else arm
        self.results = {i.id: Result(student, notebook, i) for i in items}
        self.notes: dict[str, None] = {}
        self.cell_errors: dict[int, str] = {}
        self.skipped: set[int] = set()
        self.deadline = time.monotonic() + limits.timeout
        self.sandbox_description: list[str] = []
        self.by_hand = [i for i in items if getattr(i, "by_hand", None)]  # items whose deriving cells are watched too
        self.cell_watch = sorted({f for i in self.by_hand for f in i.cell_forbidden if watchable(f)})
        self.forbidden = sorted({f for i in items for f in i.forbidden if watchable(f)} | set(self.cell_watch))
        self.derivation: dict = {}
        for item in items:
            if item.kind == "manual":
                answer = manual_answer(nb, item.manual_cell)
                self.results[item.id].points = None
                self.results[item.id].answer = answer
                if answer is None:
                    self.results[item.id].notes.append(f"no answer cell {item.manual_cell!r} in the notebook")

    def left(self) -> float:
        return self.deadline - time.monotonic()

    def ask(self, sb: Sandbox, message: dict, limit: float) -> tuple[str, dict | str | None]:
        """``("ok", answer)``, ``("interrupted", answer)``, ``("hung", None)`` or ``("died", why)``."""
        wait = max(0.0, min(limit, self.left()))
        try:
            answer = sb.request(message, wait)
            outcome = "ok"
            if answer is None:
                sb.interrupt()
                answer, outcome = sb.wait(sb.last_nonce, GRACE), "interrupted"
                if answer is None:
                    return "hung", None
        except Died as exc:
            return "died", str(exc)
        except Exception as exc:  # whatever the submission sent, the grader goes on: a dead process for this notebook
            return "died", f"the grader could not read the submission's answer ({type(exc).__name__})"
        if (why := malformed(answer)) is not None:
            return "died", f"the submission's process sent a malformed answer ({why})"
        return outcome, answer

    def run(self) -> list[Result]:
        pending = [i for i in self.items if i.kind != "manual"]
        while pending and self.left() > 0:
            cpu = int(self.limits.timeout) + 10
            with Sandbox(self.package_dir, self.limits.memory_mb, cpu, self.forbidden, self.limits.confinement) as sb:
                try:
                    self.sandbox_description = sb.start()
                except Died as exc:
                    self.notes[f"the sandbox did not start: {exc}"] = None
                    return self._finish(pending, "the sandbox did not start")
                if self.run_cells(sb):
                    pending = self.run_items(sb, pending)
                if sb.output_total > OUTPUT_CAP:
                    self.notes[f"printed {sb.output_total / 1e6:.1f} MB; the grader kept the first {OUTPUT_CAP // 1024} KB"] = (
                        None
                    )
        return self._finish(pending, f"the notebook's {self.limits.timeout:g} s ran out")

    def _finish(self, pending: list, why: str) -> list[Result]:
        for item in pending:
            self.results[item.id].notes.append(f"not graded: {why}")
        context = cell_notes(self.cell_errors) + list(self.notes)
        for result in self.results.values():
            result.context = context
        return list(self.results.values())

    def _timed_out(self, limit: float) -> str:
        if self.left() <= 0:
            return f"the notebook's {self.limits.timeout:g} s ran out"
        return f"timed out after {limit:g} s"

    def run_cells(self, sb: Sandbox) -> bool:
        """Run every cell not skipped; False if the process had to be killed (start again)."""
        self.derivation = {"pinned": None}  # what the cells that derive the by-hand items' functions did (this run)
        until = sorted({i.function for i in self.by_hand})
        for index, source in self.cells:
            if index in self.skipped:
                continue
            message = {"op": "cell", "index": index, "source": source}
            if self.cell_watch and self.derivation["pinned"] is None:
                message.update(watch=self.cell_watch, until=until)
            outcome, answer = self.ask(sb, message, self.limits.cell_timeout)
            if outcome in ("ok", "interrupted") and isinstance(answer, dict):
                self.note_derivation(index, answer)
            if outcome == "ok" and answer.get("error"):
                self.cell_errors[index] = one_line(answer["error"])
            elif outcome == "interrupted":
                self.notes[f"cell {index} {self._timed_out(self.limits.cell_timeout)} and was interrupted"] = None
            elif outcome in ("hung", "died"):
                why = self._timed_out(self.limits.cell_timeout) + " and ignored the interrupt" if outcome == "hung" else answer
                self.notes[f"cell {index}: {why}; the notebook was run again without it"] = None
                self.skipped.add(index)
                return False
        return True

    def note_derivation(self, index: int, answer: dict) -> None:
        """Keep the first forbidden call, watch switched off and later rebinding of the cells derived by hand."""
        d = self.derivation
        if answer.get("called") and "called" not in d:
            d["called"] = (index, answer["called"])
        if answer.get("watched") is False and "unwatched" not in d:
            d["unwatched"] = index
        if answer.get("defined") and d["pinned"] is None:
            d["pinned"] = index
        if answer.get("rebound") and "rebound" not in d:
            d["rebound"] = (index, answer["rebound"])

    def by_hand_note(self, item) -> str | None:
        """Why ``item``'s function does not count as derived by hand, or None (also None if it was never defined)."""
        d, task = self.derivation, item.id.split(".")[0]
        if d.get("pinned") is None:
            return None
        if "called" in d:
            cell, name = d["called"]
            return f"cell {cell} called {name}: Task {task} asks for {item.by_hand} derived by hand"
        if "unwatched" in d:
            return f"cell {d['unwatched']} switched the grader's call watch off, so the cells deriving {item.by_hand} could not be checked"
        if "rebound" in d:
            cell, names = d["rebound"]
            return (
                f"cell {cell} rebound {', '.join(names)} after the cells that derive {item.by_hand} (up to cell {d['pinned']}): "
                f"Task {task} grades {item.function} as those cells define it, so define it and what it uses there"
            )
        return None

    def run_items(self, sb: Sandbox, pending: list) -> list:
        """Grade the pending items; returns those left when the process had to be killed."""
        for n, item in enumerate(pending):
            alive = self.value_item(sb, item) if item.kind == "value" else self.code_item(sb, item)
            if not alive:
                return pending[n + 1 :]
        return []

    def value_item(self, sb: Sandbox, item) -> bool:
        result = self.results[item.id]
        outcome, answer = self.ask(sb, {"op": "value", "name": item.variable}, self.limits.call_timeout)
        if outcome != "ok":
            result.notes.append(f"reading {item.variable}: {answer or self._timed_out(self.limits.call_timeout)}")
            return outcome == "interrupted"
        if answer.get("error"):
            result.notes.append(one_line(answer["error"]))
            return True
        expected = plan(self.plans, self.notebook, item, self.arm).expected[0]
        why = self._compare(expected, answer, item)
        if why is None:
            result.points = float(item.points)
        else:
            result.failing = f"{item.variable}: {why}"
        return True

    def _compare(self, expected, answer: dict, item) -> str | None:
        """Why the answer does not match (any error decoding or comparing it is a mismatch with a one-line note)."""
        try:
            got = codec.decode(answer.get("value"))
        except Exception as exc:  # codec.decode raises CodecError for what it refuses; anything else is the same
            return f"the answer could not be read: {one_line(str(exc) or type(exc).__name__)}"
        try:
            return mismatch(expected, got, item.atol, item.rtol)
        except Exception as exc:
            return f"the answer could not be compared with the expected value ({type(exc).__name__})"

    def code_item(self, sb: Sandbox, item) -> bool:
        """Call the student's function on every case; False if the process had to be killed."""
        result, cases = self.results[item.id], plan(self.plans, self.notebook, item, self.arm)
        if getattr(item, "by_hand", None) and (why := self.by_hand_note(item)):
            result.notes.append(why)
            return True
        if getattr(item, "drive", None) is not None:
            return self.drive_item(sb, item, result, cases)
        for args, encoded, expected in zip(cases.args, cases.encoded, cases.expected):
            outcome, answer = self.call(sb, item, encoded)
            shown = f"input {show(args)}"
            if refused := self.refusal(item, outcome, answer):
                why, dead, failed = refused
                result.notes.append(f"{item.function}: {why}" if dead else why)
                if failed:
                    result.failing = shown
                return not dead
            why = one_line(answer["error"]) if answer.get("error") else self._compare(expected, answer, item)
            if why is not None:
                result.failing = f"{shown}: {why}"
                return True
        result.points = float(item.points)
        return True

    def call(self, sb: Sandbox, item, encoded: list) -> tuple[str, object]:
        """One watched call of the student's function on the ``encoded`` arguments: ``(outcome, answer)``."""
        message = {
            "op": "call",
            "function": item.function,
            "args": encoded,
            "forbidden": [f for f in item.forbidden if watchable(f)],
        }
        return self.ask(sb, message, self.limits.call_timeout)

    def refusal(self, item, outcome: str, answer) -> tuple[str, bool, bool] | None:
        """Why a call's answer ends the item before its value is looked at, as ``(why, the process died, the input
        failed)``; None if the value is to be looked at."""
        if outcome in ("hung", "died"):
            return (self._timed_out(self.limits.call_timeout) if outcome == "hung" else answer), True, True
        if "intact" not in answer:  # the function is missing, or its arguments could not be made
            return one_line(answer.get("error") or "no answer"), False, False
        if answer.get("forbidden"):
            return "called " + ", ".join(answer["forbidden"]), False, False
        if not answer.get("intact", False):
            return (
                f"{item.function} changed the grader's call watch (sys.setprofile), so its calls could not be checked",
                False,
                False,
            )
        if outcome == "interrupted":
            return f"{item.function} {self._timed_out(self.limits.call_timeout)}", False, True
        return None

    def student_call(self, sb: Sandbox, item, args: tuple):
        """One watched call of the student's function in a driven run: its decoded result (see :class:`Refused`)."""
        outcome, answer = self.call(sb, item, codec.encode(args))
        if refused := self.refusal(item, outcome, answer):
            raise Refused(refused[0], dead=refused[1])
        if answer.get("error"):
            raise CallFailed(one_line(answer["error"]))
        try:
            return codec.decode(answer.get("value"))
        except Exception as exc:
            raise CallFailed(f"its result could not be read: {one_line(str(exc) or type(exc).__name__)}") from None

    def drive_item(self, sb: Sandbox, item, result: Result, cases: Plan) -> bool:
        """The runs of a driven item, the student's function called from the grader's run; False if the process died."""
        for args, expected in zip(cases.args, cases.expected):
            shown = f"input {show(args)}"
            try:
                got = item.drive(lambda *a: self.student_call(sb, item, a), self.arm, *args)
            except Refused as exc:
                result.notes.append(one_line(str(exc)))
                result.failing = shown
                return not exc.dead
            except Exception as exc:  # the run itself failed on what the student's function returned
                result.failing = f"{shown}: the run failed ({type(exc).__name__}: {one_line(str(exc))})"
                return True
            why = self._compare(expected, {"value": codec.encode(got)}, item)
            if why is not None:
                result.failing = f"{shown}: {why}"
                return True
        result.points = float(item.points)
        return True


def grade_notebook(
    path: Path, student: str, notebook: str, items: list, plans: dict, limits: Limits, package_dir: Path, arm=None
):
    """The results of one submitted notebook, and what the sandbox did (for the run's summary).

    ``arm`` is the owner's arm (a roster's); None grades the notebook as handed in, on the course's arm.
    """
    grade_ids = [i.manual_cell for i in items if i.kind == "manual"]
    try:
        nb = submission.open_notebook(path, grade_ids, package_dir, limits.confinement)
    except (submission.Missing, submission.Unreadable) as exc:  # the submission's problem, said in the grader's words
        why = f"no {notebook}.ipynb handed in" if isinstance(exc, submission.Missing) else str(exc)[:300]
        return [Result(student, notebook, i, None if i.kind == "manual" else 0.0, context=[why]) for i in items], []
    arm_note = None
    if arm is not None:
        cells = list(nb.cells)
        try:
            k, source, differs = student_arm.restate([src for _, src in cells], arm)
            cells[k] = (cells[k][0], source)
            nb = dataclasses.replace(nb, cells=tuple(cells))
            arm_note = f"{student_arm.NOT_YOURS}: it was graded with your arm" if differs else None
        except student_arm.ArmError as exc:
            arm_note = f"{student_arm.NOT_YOURS}: {exc}, so it ran on the course's arm"
    run = NotebookRun(nb, student, notebook, items, plans, limits, package_dir, arm)
    if arm_note:
        run.notes[arm_note] = None
    results = run.run()
    for result in results:
        result.context = [*nb.notes, *result.context]
    return results, run.sandbox_description
