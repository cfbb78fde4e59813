"""The class, the grading run's state on disk, and the sheets made from it: the gradebook and its LMS exports.

A grading run's output folder holds its state and what is made from it:

* ``run.json``: the run's seed, the assigned notebooks and their items' fingerprints, the class (who is in
  it, and which folder is whose) and the warnings about folders that were not graded;
* ``results/<notebook>/<student>.json``: one :class:`Record` per (student, notebook), written as each
  notebook finishes (a run killed at student 29 keeps 28; the next run grades only what is missing or stale);
* made from those, every time: ``gradebook.csv`` (:func:`gradebook_rows`), ``grades.csv`` (one row per
  student, notebook and item), ``canvas.csv`` and ``moodle.csv`` (:data:`PRESETS`), ``marking.csv`` (the
  manual items, for the instructor to fill in; :func:`read_marks` brings the marks back) and the feedback
  pages. A row depends only on its student's records, the marks and the late rule, so regrading one
  student leaves every other row byte for byte as it was.

File names are :func:`slug` of the student's id, safe for any folder name. Every text cell of a CSV
that starts with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return gets a leading ``'`` (:func:`cell`,
OWASP's CSV injection guidance), so that no spreadsheet runs a student's folder name as a formula.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime
import hashlib
import io
import json
import math
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from grading import codec
from grading.roster import Roster

FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
MAX_HASHED_BYTES = 50 * 1024 * 1024


class GradebookError(ValueError):
    """A state the grader refuses to use: shards of different runs, a seed that is not the run's, a bad option."""


def cell(value) -> str:
    """A CSV cell: numbers as ``%g``, None as empty, text with a leading ``'`` if a spreadsheet would run it.

    Examples
    --------
    >>> [cell(x) for x in ("=HYPERLINK(1)", "@SUM", "-1+2", "ada", 2.0, None)]
    ["'=HYPERLINK(1)", "'@SUM", "'-1+2", 'ada', '2', '']
    """
    if value is None:
        return ""
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return f"{value:g}"
    text = printable(str(value))
    return "'" + text if text.startswith(FORMULA_START) else text


def uncell(text: str) -> str:
    """The text :func:`cell` escaped (a marking sheet read back)."""
    return text[1:] if text.startswith("'") and text[1:].startswith(FORMULA_START) else text


def printable(text: str) -> str:
    """``text`` as valid UTF-8 (a folder name's undecodable bytes as ``\\xNN``)."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def slug(key: str) -> str:
    """A file name for ``key``, safe for any folder name: a short readable part and a hash of the whole.

    Examples
    --------
    >>> slug("ada")
    'ada-fdee430d40'
    >>> len(slug("x" * 251)), slug("../=evil name").startswith("evil_name-")
    (51, True)
    """
    readable = re.sub(r"[^A-Za-z0-9_-]+", "_", printable(key)).strip("_")[:40] or "student"
    return f"{readable}-{hashlib.sha256(key.encode('utf-8', 'surrogateescape')).hexdigest()[:10]}"


def shard_of(key: str, n: int) -> int:
    """Which of ``n`` shards (1 to n) grades the student ``key``: a stable hash, the same on every machine."""
    return int(hashlib.sha256(key.encode("utf-8", "surrogateescape")).hexdigest(), 16) % n + 1


def parse_shard(text: str) -> tuple[int, int]:
    """``"k/n"`` as ``(k, n)`` with 1 <= k <= n."""
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", text)
    if not m or not 1 <= int(m[1]) <= int(m[2]):
        raise GradebookError(f"--shard {text!r}: expected k/n with 1 <= k <= n, e.g. 2/8")
    return int(m[1]), int(m[2])


@dataclass(frozen=True)
class Member:
    """One student of the class: ``key`` keys the gradebook (the roster's id, or the folder's name)."""

    key: str
    folder: str | None  # the submission folder, None if none was found
    name: str = ""
    section: str = ""
    ids: tuple[str, ...] = ()  # every id the student may be named by (``--student``)
    fields: tuple[tuple[str, str], ...] = ()  # the roster's identifying columns (the LMS presets)
    index: int = 0  # the place in the class (roster order, or the folders sorted): the order of the rows


def discover(submissions: Path, roster: Roster | None) -> tuple[list[Member], list[str]]:
    """The class (roster order, or the folders sorted) and a warning per folder that is not graded."""
    warnings, folders = [], []
    for p in sorted(submissions.iterdir(), key=lambda p: p.name):
        shown = printable(p.name)
        if p.name.startswith("."):
            warnings.append(f"skipped {shown!r}: its name starts with a dot")
        elif p.is_symlink() or not p.is_dir():
            warnings.append(f"skipped {shown!r}: not a folder (a link or a file)")
        else:
            folders.append(p.name)
    if roster is None:
        return [Member(f, f, printable(f), ids=(f,), index=n) for n, f in enumerate(folders)], warnings
    owned: dict[str, str] = {}
    for folder in folders:
        student = roster.owner(folder)
        if student is None:
            warnings.append(f"skipped {printable(folder)!r}: not on the roster")
        elif student.key in owned:
            warnings.append(f"skipped {printable(folder)!r}: {student.name} ({student.key}) already has {owned[student.key]!r}")
        else:
            owned[student.key] = folder
    members = [Member(s.key, owned.get(s.key), s.name, s.section, s.ids, s.fields, n) for n, s in enumerate(roster.students)]
    return members, warnings


def member_from(data: dict) -> Member:
    fields = tuple(map(tuple, data["fields"]))
    return Member(data["key"], data["folder"], data["name"], data["section"], tuple(data["ids"]), fields, data["index"])


@dataclass(frozen=True)
class Submitted:
    """What identifies a handed-in notebook: the SHA-256 of its bytes and its submission time (s since 1970)."""

    sha256: str
    time: float | None


def submitted(path: Path, manifest: dict[str, float] | None = None) -> Submitted | None:
    """The hash and time of ``path`` (None if there is no such file); never follows a link, never blocks.

    The time is the manifest's (if it names the file) or the file's modification time; a link, a device,
    a FIFO or a file over 50 MB gets an empty hash (the grader refuses to open it).
    """
    try:
        info = os.lstat(path)
    except OSError:
        return None
    when = (manifest or {}).get(str(path), info.st_mtime)
    if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_HASHED_BYTES:
        return Submitted("", when)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return Submitted("", when)
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            return Submitted("", when)
        return Submitted(hashlib.sha256(f.read(MAX_HASHED_BYTES + 1)).hexdigest(), when)


def read_manifest(path: Path, submissions: Path) -> dict[str, float]:
    """A submission-time manifest: CSV ``folder,notebook,submitted`` (ISO 8601; no zone means UTC)."""
    found = {}
    with path.open(newline="", encoding="utf-8-sig") as f:
        for line, row in enumerate(csv.DictReader(f), 2):
            try:
                when = parse_time(row["submitted"])
                found[str(submissions / row["folder"] / f"{row['notebook']}.ipynb")] = when
            except (KeyError, TypeError, ValueError) as exc:
                raise GradebookError(f"{path}: line {line}: expected folder, notebook and an ISO time ({exc})") from None
    return found


def parse_time(text: str) -> float:
    """Seconds since 1970 of an ISO 8601 time (``2026-12-24T23:59``; no zone means UTC)."""
    t = datetime.datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    return (t if t.tzinfo else t.replace(tzinfo=datetime.UTC)).timestamp()


def show_time(t: float | None) -> str:
    return "" if t is None else datetime.datetime.fromtimestamp(t, datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


@dataclass(frozen=True)
class Record:
    """The grading of one (student, notebook), as written to ``results/`` the moment it finished."""

    key: str
    notebook: str
    seed: int
    items: str  # the fingerprint of the notebook's items (:func:`fingerprint`)
    handed_in: bool
    sha256: str = ""
    time: float | None = None
    results: tuple[dict, ...] = ()  # per item: id, points, notes, failing, answer
    context: tuple[str, ...] = ()
    sandbox: tuple[str, ...] = ()

    def current(self, seed: int, items: str, now: Submitted | None) -> bool:
        """Whether this record is the grading of what is there now (same seed, items, file and time)."""
        same_file = (now is None and not self.handed_in) or (now is not None and now.sha256 == self.sha256)
        return self.seed == seed and self.items == items and same_file and (now is None or now.time == self.time)


def record_of(key: str, notebook: str, seed: int, items: str, now: Submitted | None, results: list, sandbox: list) -> Record:
    """The record of a notebook graded by :func:`grading.engine.grade_notebook`."""
    rows = tuple(
        {"id": r.item.id, "points": r.points, "notes": list(r.notes), "failing": r.failing, "answer": r.answer} for r in results
    )
    context = tuple(results[0].context) if results else ()
    if now is None:
        rows, context = (), ()
    return Record(
        key,
        notebook,
        seed,
        items,
        now is not None,
        now.sha256 if now else "",
        now.time if now else None,
        rows,
        context,
        tuple(sandbox),
    )


def failed_record(key: str, notebook: str, seed: int, items: str, now: Submitted | None, item_list: list, why: str) -> Record:
    """A notebook whose grading process failed (``why``): 0 for every automatic item, with a note."""
    rows = tuple(
        {"id": i.id, "points": None if i.kind == "manual" else 0.0, "notes": [], "failing": None, "answer": None}
        for i in item_list
    )
    return Record(key, notebook, seed, items, now is not None, now.sha256 if now else "", now.time if now else None, rows, (why,))


def _code_field(value) -> bool:
    """A field that holds code (a callable, or a tuple of them: ``reference``), whose repr names a memory address;
    what it stands for is in the fields derived from it (``forbidden``, ``cell_forbidden``) and in the plans."""
    return callable(value) or (isinstance(value, tuple) and bool(value) and all(callable(v) for v in value))


def fingerprint(items: list, plans: dict, notebook: str, arm=None) -> str:
    """A hash of a notebook's items: their fields, cases and expected values on ``arm`` (None: the course's arm; two
    runs agree iff these do)."""
    from twolink import RobotParams

    arm = RobotParams() if arm is None else arm
    parts = []
    for item in items:
        fields = {f.name: getattr(item, f.name) for f in dataclasses.fields(item) if not _code_field(getattr(item, f.name))}
        per_arm = item.kind == "value" or getattr(item, "drive", None) is not None  # (engine.per_arm)
        plan = plans.get((notebook, item.id, arm if per_arm else None))
        try:
            expected = codec.encode(plan.expected) if plan else None
        except (codec.CodecError, RecursionError):
            expected = repr(plan.expected)
        parts.append([repr(sorted(fields.items())), plan.encoded if plan else None, expected])
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=repr).encode()).hexdigest()[:16]


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8", errors="backslashreplace")
    os.replace(tmp, path)


def record_path(out: Path, key: str, notebook: str) -> Path:
    return out / "results" / notebook / f"{slug(key)}.json"


def write_record(out: Path, record: Record) -> None:
    """Write one record (atomically: a run killed mid-write leaves the previous one or none)."""
    data = dataclasses.asdict(record)
    _write_atomic(record_path(out, record.key, record.notebook), json.dumps(data, sort_keys=True, allow_nan=False))


def read_record(out: Path, key: str, notebook: str) -> Record | None:
    """The record of (``key``, ``notebook``) in ``out``, None if there is none or it cannot be read."""
    try:
        data = json.loads(record_path(out, key, notebook).read_text(encoding="utf-8"))
        return Record(
            **{**data, "results": tuple(data["results"]), "context": tuple(data["context"]), "sandbox": tuple(data["sandbox"])}
        )
    except (OSError, ValueError, TypeError, KeyError):
        return None


@dataclass(frozen=True)
class RunState:
    """``run.json``: what every record of one output folder shares (and what shards must agree on)."""

    seed: int
    notebooks: tuple[str, ...]  # the assigned notebooks, in order
    items: dict[str, str]  # notebook -> fingerprint of its items
    members: tuple[Member, ...]
    warnings: tuple[str, ...] = ()
    shard: str = ""  # "k/n" for a shard's folder

    def write(self, out: Path) -> None:
        data = dataclasses.asdict(self)
        _write_atomic(out / "run.json", json.dumps(data, indent=1, sort_keys=True))

    @classmethod
    def read(cls, out: Path) -> RunState | None:
        try:
            data = json.loads((out / "run.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        members = tuple(member_from(m) for m in data["members"])
        return cls(data["seed"], tuple(data["notebooks"]), data["items"], members, tuple(data["warnings"]), data["shard"])


def merge_states(states: list[tuple[Path, RunState]]) -> RunState:
    """The state of the whole class from its shards' (refused if they are not shards of one run)."""
    (first_dir, first), *rest = states
    for where, s in rest:
        for what, a, b in (
            ("seed", first.seed, s.seed),
            ("items", first.items, s.items),
            ("notebooks", first.notebooks, s.notebooks),
        ):
            if a != b:
                raise GradebookError(
                    f"{where} and {first_dir} were graded with different {what} ({b} and {a}): they are not shards of one run; "
                    "grade every shard with the same --seed, items and NOTEBOOKS"
                )
    shards = sorted(s.shard for _, s in states)
    n = {int(x.split("/")[1]) for x in shards if x}
    if "" in shards or len(n) != 1 or shards != sorted(f"{k}/{n0}" for n0 in n for k in range(1, n0 + 1)):
        raise GradebookError(f"the folders are shards {shards}; expected every shard 1/n to n/n of one run exactly once")
    members = sorted({m.key: m for _, s in states for m in s.members}.values(), key=lambda m: m.index)
    warnings = dict.fromkeys(w for _, s in states for w in s.warnings)
    return RunState(first.seed, first.notebooks, first.items, tuple(members), tuple(warnings))


class LateRule(Protocol):
    """How many of a notebook's ``points`` a submission ``late`` seconds after the due time loses."""

    def penalty(self, late: float, points: float) -> float: ...


@dataclass(frozen=True)
class PerDay:
    """``fraction`` of the points per day or part of a day late, at most ``cap`` of them.

    Examples
    --------
    >>> PerDay(0.1).penalty(3600, 4.0), PerDay(0.1).penalty(86401, 4.0), PerDay(0.5).penalty(9e6, 4.0)
    (0.4, 0.8, 4.0)
    """

    fraction: float = 0.1
    cap: float = 1.0

    def __post_init__(self):
        if not (0 <= self.fraction <= 1 and 0 <= self.cap <= 1):
            raise GradebookError(f"a late penalty per day is a fraction from 0 to 1, got {self.fraction} (cap {self.cap})")

    def penalty(self, late: float, points: float) -> float:
        if late <= 0:
            return 0.0
        return round(min(self.cap, self.fraction * math.ceil(late / 86400)) * points, 6)


@dataclass(frozen=True)
class Due:
    """The due time of each notebook (``default`` for those not named) and the late rule."""

    default: float | None = None
    per_notebook: dict[str, float] = field(default_factory=dict)
    rule: LateRule = PerDay(0.0)

    def late(self, notebook: str, t: float | None) -> float:
        due = self.per_notebook.get(notebook, self.default)
        return 0.0 if due is None or t is None else max(0.0, t - due)


LONG_COLUMNS = ["student", "notebook", "item", "points", "max_points"]
MARK_COLUMNS = ["student", "name", "notebook", "item", "max_points", "points", "comment", "answer"]


@dataclass(frozen=True)
class Mark:
    """The instructor's mark of one manual item."""

    points: float | None
    comment: str = ""


def read_marks(path: Path, items: dict[str, list]) -> tuple[dict[tuple[str, str, str], Mark], list[str]]:
    """The marks of ``marking.csv`` by (student, notebook, item), and a warning per mark that is not used."""
    if not path.is_file():
        return {}, []
    marks, warnings = {}, []
    maxima = {(nb, i.id): float(i.points) for nb, its in items.items() for i in its if i.kind == "manual"}
    with path.open(newline="", encoding="utf-8-sig") as f:
        for line, row in enumerate(csv.DictReader(f), 2):
            key = tuple(uncell(row.get(c) or "") for c in ("student", "notebook", "item"))
            text, comment = uncell((row.get("points") or "").strip()), uncell(row.get("comment") or "")
            if key[1:] not in maxima:
                warnings.append(f"marking.csv line {line}: {key[1]}:{key[2]} is not a manual item; ignored")
                continue
            points = None
            if text:
                try:
                    points = float(text)
                except ValueError:
                    points = -1.0
                if not 0 <= points <= maxima[key[1:]]:
                    warnings.append(
                        f"marking.csv line {line}: points {text!r} is not a number from 0 to {maxima[key[1:]]:g}; ignored"
                    )
                    points = None
            marks[key] = Mark(points, comment)
    return marks, warnings


@dataclass(frozen=True)
class NotebookScore:
    """One student's notebook, as the gradebook and the feedback page show it."""

    status: str  # "graded", "not handed in", "not graded yet"
    items: dict[str, float | None]  # item id -> points (a manual item's: the mark, or None)
    points: float
    penalty: float
    late: float
    record: Record | None

    @property
    def total(self) -> float:
        return max(0.0, round(self.points - self.penalty, 6))


def score(items: list, record: Record | None, member: Member, notebook: str, marks: dict, due: Due) -> NotebookScore:
    """The points of one notebook: the record's automatic points, the marks, the late penalty."""
    if record is None:
        status = "not handed in" if member.folder is None else "not graded yet"
        return NotebookScore(status, {i.id: None for i in items}, 0.0, 0.0, 0.0, None)
    if not record.handed_in:
        return NotebookScore("not handed in", {i.id: 0.0 if i.kind != "manual" else None for i in items}, 0.0, 0.0, 0.0, record)
    got = {r["id"]: r["points"] for r in record.results}
    points = {}
    for item in items:
        if item.kind == "manual":
            mark = marks.get((member.key, notebook, item.id))
            points[item.id] = mark.points if mark else None
        else:
            p = got.get(item.id)
            points[item.id] = float(p) if isinstance(p, int | float) and not isinstance(p, bool) else 0.0
    raw = round(sum(p for p in points.values() if p is not None), 6)
    late = due.late(notebook, record.time)
    penalty = due.rule.penalty(late, raw) if late else 0.0
    return NotebookScore("graded", points, raw, penalty, late, record)


def scores(state: RunState, items: dict[str, list], out: Path, marks: dict, due: Due) -> dict[str, dict[str, NotebookScore]]:
    """Every student's every assigned notebook."""
    return {
        m.key: {nb: score(items[nb], read_record(out, m.key, nb), m, nb, marks, due) for nb in state.notebooks}
        for m in state.members
    }


def columns(state: RunState, items: dict[str, list]) -> list[str]:
    """The gradebook's header (see README, "Grading")."""
    head = ["student", "name", "section", "folder", "status", "seed"]
    for nb in state.notebooks:
        head += [f"{nb}:{i.id}" for i in items[nb]]
        head += [f"{nb}:{c}" for c in ("points", "late_penalty", "total", "max", "submitted", "sha256", "status")]
    return head + ["total", "max_total"]


def _max(items: list) -> float:
    return sum(float(i.points) for i in items)


def gradebook_rows(state: RunState, items: dict[str, list], table: dict) -> list[list[str]]:
    """``gradebook.csv``: one row per student (the header first)."""
    rows = [[cell(c) for c in columns(state, items)]]
    for m in state.members:
        per = table[m.key]
        statuses = {s.status for s in per.values()}
        status = (
            "no submission" if m.folder is None else "graded" if statuses <= {"graded", "not handed in"} else "not graded yet"
        )
        row = [m.key, m.name, m.section, m.folder, status, state.seed]
        for nb in state.notebooks:
            s = per[nb]
            rec = s.record
            row += [s.items[i.id] for i in items[nb]]
            row += [s.points, s.penalty, s.total, _max(items[nb])]
            row += [show_time(rec.time) if rec else None, rec.sha256 if rec else None, s.status]
        row += [round(sum(s.total for s in per.values()), 6), sum(_max(items[nb]) for nb in state.notebooks)]
        rows.append([cell(v) for v in row])
    return rows


def long_rows(state: RunState, items: dict[str, list], table: dict) -> list[list[str]]:
    """``grades.csv``: one row per student, notebook and item (``points`` empty for an unmarked manual item)."""
    rows = [LONG_COLUMNS]
    for m in state.members:
        for nb in state.notebooks:
            rows += [
                [cell(m.key), cell(nb), cell(i.id), cell(table[m.key][nb].items[i.id]), cell(float(i.points))] for i in items[nb]
            ]
    return rows


def marking_rows(state: RunState, items: dict[str, list], table: dict, marks: dict) -> list[list[str]]:
    """``marking.csv``: one row per student and manual item, the instructor's marks kept, the answer text."""
    rows = [MARK_COLUMNS]
    for m in state.members:
        for nb in state.notebooks:
            rec = table[m.key][nb].record
            answers = {r["id"]: r["answer"] for r in rec.results} if rec else {}
            for item in (i for i in items[nb] if i.kind == "manual"):
                mark = marks.get((m.key, nb, item.id), Mark(None))
                answer = answers.get(item.id)
                answer = (
                    "(not handed in)" if rec is None or not rec.handed_in else "(no answer cell)" if answer is None else answer
                )
                rows.append(
                    [cell(v) for v in (m.key, m.name, nb, item.id, float(item.points), mark.points, mark.comment, answer)]
                )
    return rows


def canvas_rows(state: RunState, items: dict[str, list], table: dict) -> list[list[str]]:
    """Canvas's gradebook import: ``Student, ID, SIS User ID, SIS Login ID, Section``, a column per notebook.

    Canvas identifies a row by ID (or SIS User ID, or the name); a column named as an existing assignment
    (``Name (id)`` as Canvas exports it) updates it, any other name creates an assignment (Canvas Instructor
    Guide, "How do I import grades in the Gradebook?").
    """
    rows = [["Student", "ID", "SIS User ID", "SIS Login ID", "Section", *state.notebooks]]
    for m in state.members:
        f = dict(m.fields)
        ident = [m.name, f.get("ID", m.key), f.get("SIS User ID", ""), f.get("SIS Login ID", ""), m.section]
        rows.append([cell(v) for v in (*ident, *(table[m.key][nb].total for nb in state.notebooks))])
    return rows


def moodle_rows(state: RunState, items: dict[str, list], table: dict) -> list[list[str]]:
    """Moodle's "Import grades from CSV": identifier columns (one is mapped to the user), a column per notebook.

    A Moodle roster's own columns (username, ID number, email) are kept; otherwise the key is ``Username``.
    At import, "Identify user" maps one of them, and each notebook column is mapped to a grade item.
    """
    moodle = [c for c, _ in state.members[0].fields] if state.members and state.members[0].fields else []
    ident_cols = [c for c in ("Username", "ID number", "Email address") if c in moodle] or ["Username"]
    rows = [[*ident_cols, *state.notebooks]]
    for m in state.members:
        f = dict(m.fields)
        ident = [f.get(c, m.key) if moodle else m.key for c in ident_cols]
        rows.append([cell(v) for v in (*ident, *(table[m.key][nb].total for nb in state.notebooks))])
    return rows


PRESETS = {"canvas.csv": canvas_rows, "moodle.csv": moodle_rows}


def to_csv(rows: list[list[str]]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def write_sheets(out: Path, state: RunState, items: dict[str, list], table: dict, marks: dict) -> None:
    """Write ``gradebook.csv``, ``grades.csv``, the LMS presets and ``marking.csv`` (each atomically)."""
    sheets = {"gradebook.csv": gradebook_rows, "grades.csv": long_rows, **PRESETS}
    for name, rows in sheets.items():
        _write_atomic(out / name, to_csv(rows(state, items, table)))
    if any(i.kind == "manual" for nb in state.notebooks for i in items[nb]):
        _write_atomic(out / "marking.csv", to_csv(marking_rows(state, items, table, marks)))
