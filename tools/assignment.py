"""Write the assignment edition: the chapters with the course's tasks blank, not only the exercises (``make assignment``).

Built from the same sources as the book (the book shows them unchanged), with nbgrader's conventions:

* **Task cells.** A code cell whose metadata is ``{"nbgrader": {"grade_id": "task...", "solution": true, "grade": false,
  "locked": false, "task": false, "schema_version": 3}}`` holds the teacher's answer to one of the course's tasks
  between ``### BEGIN SOLUTION`` and ``### END SOLUTION``. Each region becomes ``# YOUR CODE HERE`` and a
  ``raise NotImplementedError("Task N: write f(args)")`` (inside a function: its signature; at the top level: the
  names the region assigns). What to write stays in the source around the region: a function's signature and its
  docstring (what it returns, in which units), or a ``# Task N: name, ... (units)`` comment above a named value.
* **Exercise cells** (regions in cells without a task ``grade_id``) and markdown cells tagged ``solution`` are
  blanked and dropped by the student edition's own code (:func:`student.student_notebook`, nbgrader's
  ``ClearSolutions``), so a blank exercise still says "not yet".
* **Task results.** A cell tagged :data:`RESULT_TAG` (``task-result``) is dropped: its whole content is the task's
  result, e.g. the paragraph that explains what the teacher's run shows, or a cell that prints numbers only the
  teacher's answer explains. The rule: tag a cell ``task-result`` when nothing in it is narrative a student needs
  before doing the task; a cell that mixes both is split, and only the result part is tagged.
* **Manual answers.** A markdown cell with ``"grade": true, "solution": true, "points": N`` is an answer cell the
  instructor marks (nbgrader's "manually graded answer"). In the sources it is tagged ``remove-cell``, so the book does
  not show it, and holds the question and a model answer between the markers; here the model answer becomes
  ``YOUR ANSWER HERE`` and the ``remove-cell`` tag goes. Its ``grade_id`` stays for the grader.
* **Summaries.** A chapter's ``## Summary`` section quotes the tasks' results; its body becomes
  :data:`SUMMARY_STUB`, so the student writes it from their own runs.
* Outputs are cleared and the test markers (``# NBVAL_CHECK_OUTPUT``, ``# NBVAL_IGNORE_OUTPUT`` and their tags) go;
  the nbgrader metadata of the task and answer cells stays, every other cell's is removed.

Writes ``_build/assignment/notebooks/<chapter>.ipynb`` for every chapter of ``notebooks/`` (not ``book/``), a
README for the student repository and ``binder/environment.yml`` (the package's runtime dependencies; each notebook's
launch cell installs ``twolink`` itself), so that the folder can be published as the repository students launch from.

With a class roster (``make assignment ROSTER=roster.csv``, a Canvas or Moodle export read by
:mod:`grading.roster`), every student gets an assignment of their own, ``DIR/<student key>/`` (notebooks, README,
binder), whose notebooks state that student's arm in their arm cell (:mod:`grading.student_arm`: drawn from the
book's sensible ranges with a seed only the course secret gives), and ``DIR/arms.csv`` lists every student's arm for
the instructor (keep it, like the secret, out of what students get). Without a roster the edition is the course's arm.

Usage: ``python tools/assignment.py [--out DIR] [--roster CSV] [NOTEBOOK ...]``.
"""

from __future__ import annotations

import argparse
import ast
import csv
import re
import shutil
import sys
import textwrap
from pathlib import Path

import nbformat

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1])]
import student  # noqa: E402  (the student edition's blanking: exercise regions, solution cells, outputs)
from grading import engine, student_arm  # noqa: E402  (engine: the hidden tests' items, for the README)
from grading import roster as rosters  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "_build" / "assignment"
HIDDEN = ROOT / "instructor" / "hidden"
TASK_PREFIX = "task"
RESULT_TAG = "task-result"
TEXT_STUB = "YOUR ANSWER HERE"  # nbgrader's text stub
SUMMARY_STUB = "YOUR SUMMARY HERE: what this chapter's tasks showed, in your own words, with the numbers of your runs."
SUMMARY = re.compile(r"^## Summary[ \t]*$(.*?)(?=^#{1,2} |\Z)", re.M | re.S)
NBVAL_MARKERS = ("# NBVAL_CHECK_OUTPUT", "# NBVAL_IGNORE_OUTPUT")
NBVAL_TAGS = {"nbval-check-output", "nbval-ignore-output", "nbval-skip"}

STUDENT_README = """# {title}: the assignment

One notebook per chapter in `notebooks/`. The narrative is the book's; the course's tasks and the exercises are blank.
Each blank says what to write: a function's signature and docstring (what it returns, in which units), or a
`# Task N: ...` comment naming a value. Fill in every `raise NotImplementedError(...)` and every `# YOUR CODE HERE`,
answer the questions in the cells that read `YOUR ANSWER HERE`, run the notebook from the top, and hand in the
notebooks. `check(...)` cells give practice feedback on the exercises; the tasks are graded after you hand in.
"""
GRADING_README = """
## How the hand-in is graded

The course report states no weighting of its five tasks, so each task weighs the same: {per_task} points per chapter,
{total} in all. Of these, {auto} points ({share:.0%}) are graded automatically after you hand in: your notebook is run
from the top, and each item below calls your own functions on inputs and arms the grader draws, or reads the value your
run leaves in the named variable (on your arm). The "explain" answers ({manual} points) are marked by the instructor.
Each line gives the item, its points and its tolerance, as the feedback page prints it.

{table}
"""
OWN_ARM_README = """
**Your arm.** These notebooks are yours alone: in each, the first cell that defines the arm (the line
`p = RobotParams(...)`, `P = ...` in Chapters 2 and 4) holds your robot's parameters, and every task is done and
graded on it. The numbers the text quotes are the worked example of the course's arm (`RobotParams()`): check your
method on it if you like, then do the tasks on yours. Do not change the arm cell; the grader puts your arm back into
it and notes "{not_yours}" if it was changed.
"""
ARM_NOTE = (
    "**Your arm.** The cell above states your arm, `{name} = RobotParams(...)`; the tasks are done and graded on it. "
    "Where the text quotes a number, it is the course's arm's worked example (`RobotParams()`); your arm's are yours to compute. "
    "The exercises' checks are handed your arm, `check(id, answer, {name})`: answer them for it (or hand a check "
    "`RobotParams()` to try your method on the course's arm first)."
)
#: The columns of the instructor's list of drawn arms (``arms.csv``): the student, then the arm's fields (SI units).
ARM_COLUMNS = ("key", "name", *student_arm.DECIMALS)


def grading_section(items_by_notebook: dict[str, list] | None = None) -> str:
    """The README's section on grading: the points of every chapter's items, with their tolerances (``describe``)."""
    items_by_notebook = engine.load_items(HIDDEN) if items_by_notebook is None else items_by_notebook
    totals = {nb: sum(i.points for i in items) for nb, items in items_by_notebook.items()}
    if len(set(totals.values())) != 1:
        raise ValueError(f"the tasks weigh the same: every chapter's items add up to the same points, got {totals}")
    auto = sum(i.points for items in items_by_notebook.values() for i in items if i.kind != "manual")
    lines = ["| chapter | graded automatically | by the instructor |", "|---|---|---|"]
    lines += [
        f"| {nb} | {sum(i.points for i in items if i.kind != 'manual'):g} | {sum(i.points for i in items if i.kind == 'manual'):g} |"
        for nb, items in sorted(items_by_notebook.items())
    ]
    for nb, items in sorted(items_by_notebook.items()):
        lines += ["", f"**{nb}**", ""] + [
            f"- `{i.id}` ({i.points:g} point{'s' if i.points != 1 else ''}): {i.describe}" for i in items
        ]
    total = sum(totals.values())
    return GRADING_README.format(
        per_task=f"{next(iter(totals.values())):g}",
        total=f"{total:g}",
        auto=f"{auto:g}",
        share=auto / total,
        manual=f"{total - auto:g}",
        table="\n".join(lines),
    )


def grade_id(cell) -> str:
    return str(cell.get("metadata", {}).get("nbgrader", {}).get("grade_id", ""))


def is_manual(cell) -> bool:
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return cell.cell_type == "markdown" and bool(meta.get("grade")) and bool(meta.get("solution"))


def task_label(gid: str) -> str:
    """``task1c-drift`` -> ``Task 1c``."""
    m = re.match(rf"{TASK_PREFIX}(\w+?)-", gid + "-")
    return f"Task {m.group(1)}" if m else "Task"


def _what(source: str, begin_line: int, region: str) -> str:
    """What a region asks for: ``write f(a, b)`` if it is a function's body, else ``compute x, y``."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        tree = None
    if tree is not None:
        inner, owner = None, {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                owner.update({id(child): node.name for child in node.body})
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.lineno < begin_line <= node.end_lineno:
                if inner is None or node.lineno > inner.lineno:
                    inner = node
        if inner is not None:
            name = f"{owner[id(inner)]}.{inner.name}" if id(inner) in owner else inner.name
            return f"write {name}({ast.unparse(inner.args)})"
    try:
        body = ast.parse(textwrap.dedent(region)).body
    except SyntaxError:
        body = []
    names = []
    for node in body:
        targets = (
            node.targets
            if isinstance(node, ast.Assign)
            else [node.target]
            if isinstance(node, ast.AugAssign | ast.AnnAssign)  # not a loop's variable: the loop is the student's
            else []
        )
        for t in targets:
            names += [n.id for n in ast.walk(t) if isinstance(n, ast.Name) and n.id not in names]
    return f"compute {', '.join(names)}" if names else "fill in this blank"


def blank_task_source(source: str, label: str) -> str:
    """A task cell's source with each marked region replaced by ``# YOUR CODE HERE`` and a NotImplementedError."""
    lines, out, k = source.split("\n"), [], 0
    while k < len(lines):
        line = lines[k]
        if student.BEGIN not in line:
            out.append(line)
            k += 1
            continue
        end = next((j for j in range(k + 1, len(lines)) if student.END in lines[j]), None)
        if end is None:
            raise ValueError(f"{label}: a {student.BEGIN!r} without its {student.END!r} in:\n{source}")
        indent = line[: len(line) - len(line.lstrip())]
        what = _what(source, k + 1, "\n".join(lines[k + 1 : end]))
        out += [f"{indent}{student.STUB}", f'{indent}raise NotImplementedError("{label}: {what}")']
        k = end + 1
    return "\n".join(out)


def answered(blank_source: str, teacher_source: str) -> str:
    """A blank task cell with the teacher's regions put back in place of each stub and its ``raise`` (the lint's
    "teacher's answers pasted into the blanks"; a student's cell whose blanks they did not touch, answered)."""
    regions = [r.rstrip("\n").split("\n")[1:-1] for r in student.solution_regions(teacher_source)]  # without the markers
    lines, out, k, n = blank_source.split("\n"), [], 0, 0
    while n < len(lines):
        if (
            lines[n].strip() == student.STUB
            and "raise NotImplementedError(" in "".join(lines[n + 1 : n + 2])
            and k < len(regions)
        ):
            out += regions[k]
            k, n = k + 1, n + 2
        else:
            out.append(lines[n])
            n += 1
    return "\n".join(out)


def blank_manual_source(source: str) -> str:
    """A manual answer cell: the question stays, the model answer becomes nbgrader's text stub."""
    if student.BEGIN not in source:
        return TEXT_STUB
    head, rest = source.split(student.BEGIN, 1)
    tail = rest.split(student.END, 1)[1] if student.END in rest else ""
    return (head + TEXT_STUB + tail).strip("\n")


def _strip_markers(cell) -> None:
    if cell.cell_type == "code":
        cell.source = "\n".join(x for x in cell.source.split("\n") if x.strip() not in NBVAL_MARKERS)
    tags = cell.get("metadata", {}).get("tags")
    if tags is not None:
        cell.metadata.tags = [t for t in tags if t not in NBVAL_TAGS]
        if not cell.metadata.tags:
            del cell.metadata["tags"]


def assignment_notebook(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """The assignment edition of one chapter (a new object; ``nb`` is not changed)."""
    out = nbformat.reads(nbformat.writes(nb), as_version=4)
    out.cells = [c for c in out.cells if RESULT_TAG not in c.get("metadata", {}).get("tags", [])]
    kept = {}  # nbgrader metadata of the task and answer cells, by cell id
    for cell in out.cells:
        if student.is_task_cell(cell):
            cell.source = blank_task_source(cell.source, task_label(grade_id(cell)))
        elif is_manual(cell):
            cell.source = blank_manual_source(cell.source)
            cell.metadata.tags = [t for t in cell.metadata.get("tags", []) if t != "remove-cell"]
            if not cell.metadata.tags:
                del cell.metadata["tags"]
        else:
            continue
        kept[cell.id] = cell.metadata.pop("nbgrader")
    for cell in out.cells:
        if cell.cell_type == "markdown":
            cell.source = SUMMARY.sub(f"## Summary\n\n{SUMMARY_STUB}\n\n", cell.source).rstrip("\n")
    out = student.student_notebook(out)  # exercise regions, solution cells, outputs
    for cell in out.cells:
        if cell.get("id") in kept:
            cell.metadata["nbgrader"] = kept[cell.id]
        _strip_markers(cell)
    nbformat.validate(out)
    return out


def chapters() -> list[Path]:
    return sorted((ROOT / "notebooks").glob("*.ipynb"))


def write_assignment(out: Path = OUT, paths: list[Path] | None = None) -> list[Path]:
    """Write the assignment edition of ``paths`` (default: every chapter) into ``out``; return the files written."""
    written = []
    if paths is None:  # the whole edition: no notebook of an earlier build stays
        for stale in (out / "notebooks").glob("*.ipynb"):
            stale.unlink()
    for path in paths or chapters():
        target = out / "notebooks" / path.name
        target.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(assignment_notebook(nbformat.read(path, as_version=4)), target)
        written.append(target)
    write_support(out)
    return written


def write_support(out: Path, readme: str = "") -> None:
    """The student repository's README (with ``readme`` appended) and ``binder/environment.yml``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "README.md").write_text(STUDENT_README.format(title="twolink-book") + grading_section() + readme)
    (out / "binder").mkdir(parents=True, exist_ok=True)
    shutil.copy2(ROOT / "binder" / "environment.yml", out / "binder" / "environment.yml")  # no postBuild: no package here


def own_arm(nb: nbformat.NotebookNode, p) -> nbformat.NotebookNode:
    """One student's copy of an assignment notebook: their arm in the arm cell, and a note under it."""
    out, _ = student_arm.with_arm(nb, p)
    index, node = student_arm.find_arm(out)
    note = nbformat.v4.new_markdown_cell(ARM_NOTE.format(name=node.targets[0].id))
    note.id = "your-arm"
    out.cells.insert(index + 1, note)
    return out


def write_class(roster_path: Path, out: Path = OUT, paths: list[Path] | None = None, secret: bytes | None = None) -> list:
    """One assignment per student of the roster, ``out/<key>/``, and ``out/arms.csv``; returns the students' arms."""
    roster = rosters.Roster.read(roster_path)
    secret = student_arm.course_secret() if secret is None else secret
    taken = {"notebooks", "binder", "README.md", "arms.csv"}
    bad = [s.key for s in roster.students if not re.fullmatch(r"[\w.@+-]+", s.key) or s.key.startswith(".") or s.key in taken]
    if bad:
        raise rosters.RosterError(f"{roster_path}: keys {bad[:5]} cannot name a folder (letters, digits, . _ @ + - only)")
    edition = {path.name: assignment_notebook(nbformat.read(path, as_version=4)) for path in paths or chapters()}
    arms = []
    for s in roster.students:
        p = student_arm.arm_for(s, secret)
        folder = out / s.key
        if folder.exists():
            shutil.rmtree(folder)
        write_support(folder, OWN_ARM_README.format(not_yours=student_arm.NOT_YOURS))
        (folder / "notebooks").mkdir()
        for name, nb in edition.items():
            nbformat.write(own_arm(nb, p), folder / "notebooks" / name)
        arms.append((s, p))
    with (out / "arms.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(ARM_COLUMNS)
        for s, p in arms:
            w.writerow([s.key, s.name, *(getattr(p, k) for k in student_arm.DECIMALS)])
    return arms


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--roster", type=Path, help="a class roster (Canvas or Moodle CSV): one assignment per student")
    ap.add_argument("paths", nargs="*", type=Path)
    args = ap.parse_args(argv)
    if args.roster:
        arms = write_class(args.roster, args.out, args.paths or None)
        print(
            f"assignment edition: {len(arms)} students, each with their own arm, in {args.out}/<key>/ (arms: {args.out / 'arms.csv'})"
        )
        return 0
    written = write_assignment(args.out, args.paths or None)
    n_task = sum(
        sum(len(student.solution_regions(c.source)) for c in nbformat.read(p, as_version=4).cells if student.is_task_cell(c))
        for p in (args.paths or chapters())
    )
    print(f"assignment edition: {len(written)} notebooks in {args.out} ({n_task} task regions blanked, besides the exercises)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
