"""The assignment edition (``make assignment``, ``tools/assignment.py``) and the hidden tests' items (``instructor/hidden``).

* On a small made-up notebook: a task region becomes ``# YOUR CODE HERE`` and a NotImplementedError naming the
  function (or the values) to write; a ``task-result`` cell goes; a manual answer cell keeps its question and
  grade id and loses its model answer.
* On every chapter: one notebook per chapter, valid nbformat, no solution text (no markers, none of the distinctive
  lines of the teacher's regions, none of the dropped result cells), no outputs, no test markers; every heading
  of the book's text stays.
* Against the items of ``instructor/hidden/NN_*.py``: every function and value an item grades is left blank in the
  assignment with its units stated, and is defined in the teacher's notebook; every manual item's answer cell is
  there with its ``grade_id`` and points (and hidden from the book); the teacher's graded functions do not call the
  package functions the item forbids (a static check of the source, following the notebook's imports and the
  notebook's own helpers the function calls).
"""

from __future__ import annotations

import ast
import importlib.util
import re
import sys
import types
from pathlib import Path

import nbformat
import numpy as np
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import assignment  # noqa: E402
import student  # noqa: E402

from twolink import RobotParams  # noqa: E402

HIDDEN = ROOT / "instructor" / "hidden"
UNITS = re.compile(r"(\brad\b|\bm\b|\bmm\b|\bs\b|\bkg\b|N m|\bdeg\b|m/s|1/s)")
HEADING = re.compile(r"^#{1,6} \S")


# ------------------------------------------------------------------ a made-up notebook


def _task_meta(grade_id):
    nbg = {"grade": False, "grade_id": grade_id, "locked": False, "schema_version": 3, "solution": True, "task": False}
    return {"nbgrader": nbg}


def test_assignment_notebook_blanks_tasks_drops_results_keeps_questions():
    manual = {"nbgrader": {"grade": True, "solution": True, "points": 2, "grade_id": "task9-why", "locked": False}}
    teacher = new_notebook(
        cells=[
            new_markdown_cell("# Title\n\nSome narrative."),
            new_code_cell(
                'def twice(x):\n    """2 x, in m."""\n    ### BEGIN SOLUTION\n    return 2 * x\n    ### END SOLUTION\n\n\n'
                "# Task 9: k, the answer (m)\n### BEGIN SOLUTION\nk = twice(21)\n### END SOLUTION\nprint(k)",
                metadata=_task_meta("task9-code"),
            ),
            new_code_cell("# NBVAL_CHECK_OUTPUT\nprint(k)", outputs=[nbformat.v4.new_output("stream", text="42\n")]),
            new_markdown_cell("k is 42 because ...", metadata={"tags": ["task-result"]}),
            new_markdown_cell(
                "**Task 9, explain.** Why?\n\n### BEGIN SOLUTION\nBecause.\n### END SOLUTION",
                metadata={**manual, "tags": ["remove-cell"]},
            ),
            new_code_cell('e = None\n### BEGIN SOLUTION\ne = 1\n### END SOLUTION\ncheck("0.1", e)'),
        ]
    )
    out = assignment.assignment_notebook(teacher)
    src = [c.source for c in out.cells]
    assert len(out.cells) == 5 and not any("42 because" in s for s in src)
    assert 'raise NotImplementedError("Task 9: write twice(x)")' in src[1] and '"""2 x, in m."""' in src[1]
    assert 'raise NotImplementedError("Task 9: compute k")' in src[1] and "return 2 * x" not in src[1]
    assert "k = twice(21)" not in src[1] and src[1].count(student.STUB) == 2
    assert src[2] == "print(k)" and not out.cells[2].outputs
    assert src[3] == "**Task 9, explain.** Why?\n\nYOUR ANSWER HERE" and out.cells[3].metadata.nbgrader["grade_id"] == "task9-why"
    assert "tags" not in out.cells[3].metadata  # the book hides it; the assignment shows it
    assert src[4] == 'e = None\n# YOUR CODE HERE\ncheck("0.1", e)'  # an exercise: the student edition's blank
    assert out.cells[1].metadata.nbgrader["grade_id"] == "task9-code" and "nbgrader" not in out.cells[4].metadata
    for cell in out.cells:
        if cell.cell_type == "code":
            compile(cell.source, "<assignment>", "exec")
    # the student edition keeps the task worked (without the markers); the task's question, answered by it, is the assignment's
    st = student.student_notebook(teacher)
    assert "k = twice(21)" in st.cells[1].source and "BEGIN SOLUTION" not in st.cells[1].source
    assert not any("Task 9, explain" in c.source for c in st.cells)
    assert len(teacher.cells) == 6 and "return 2 * x" in teacher.cells[1].source  # the source is untouched


def test_task_stubs_name_methods_and_an_open_region_is_refused():
    src = "class K:\n    def step(self, e):\n        ### BEGIN SOLUTION\n        return e\n        ### END SOLUTION\n"
    blank = assignment.blank_task_source(src, "Task 4")
    assert '        raise NotImplementedError("Task 4: write K.step(self, e)")' in blank and "return e" not in blank
    with pytest.raises(ValueError, match="without its"):
        assignment.blank_task_source("### BEGIN SOLUTION\nx = 1\n", "Task 4")


# ------------------------------------------------------------------ the chapters


@pytest.fixture(scope="module")
def edition(tmp_path_factory):
    out = tmp_path_factory.mktemp("assignment")
    written = assignment.write_assignment(out)
    return {p.stem: nbformat.read(p, as_version=4) for p in written}


def teacher(stem: str) -> nbformat.NotebookNode:
    return nbformat.read(ROOT / "notebooks" / f"{stem}.ipynb", as_version=4)


def test_nbgrader_accepts_the_metadata(edition):
    """nbgrader's own validator (schema version 3) on the teacher's chapters and on the assignment edition."""
    from nbgrader.nbgraderformat import MetadataValidator, ValidationError

    validator = MetadataValidator()
    for stem, nb in edition.items():
        validator.validate_nb(teacher(stem))
        validator.validate_nb(nb)
    broken = new_notebook(
        cells=[new_markdown_cell("Why?", metadata={"nbgrader": {**_task_meta("x")["nbgrader"], "grade": True}})]
    )
    with pytest.raises(ValidationError, match="points"):
        validator.validate_nb(broken)  # a graded answer without points: the validator does check


def test_one_notebook_per_chapter(edition, tmp_path):
    assert sorted(edition) == sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assignment.write_assignment(tmp_path)
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file()) == sorted(
        ["README.md", "binder/environment.yml", *(f"notebooks/{stem}.ipynb" for stem in edition)]
    )  # nothing of the teacher's side: no instructor/, no book/, no sources
    for nb in edition.values():
        nbformat.validate(nb)


def test_no_solution_text_outputs_or_test_markers(edition):
    for stem, nb in edition.items():
        for cell in nb.cells:
            for marker in ("BEGIN SOLUTION", "END SOLUTION", "NBVAL_CHECK_OUTPUT", "NBVAL_IGNORE_OUTPUT"):
                assert marker not in cell.source, f"{stem}: {marker} left in {cell.source[:80]!r}"
            assert not set(cell.metadata.get("tags", [])) & (assignment.NBVAL_TAGS | {"solution", assignment.RESULT_TAG})
            if cell.cell_type == "code":
                assert not cell.outputs and cell.execution_count is None


def _regions(source: str) -> list[str]:
    return student.solution_regions(source)


def test_distinctive_lines_of_every_solution_are_gone(edition):
    """Every line of a teacher's region (tasks, exercises, answers) that appears nowhere else in the chapter is absent."""
    checked = 0
    for stem, nb in edition.items():
        t = teacher(stem)
        inside = [line.strip() for c in t.cells for r in _regions(c.source) for line in r.splitlines()[1:-1]]
        outside = "\n".join(re.sub(r"### BEGIN SOLUTION.*?### END SOLUTION", "", c.source, flags=re.S) for c in t.cells)
        distinctive = {line for line in inside if len(line) >= 12 and line not in outside}
        text = "\n".join(c.source for c in nb.cells)
        left = sorted(line for line in distinctive if line in text)
        assert not left, f"{stem}: solution lines left in the assignment: {left[:5]}"
        dropped = [c.source for c in t.cells if assignment.RESULT_TAG in c.metadata.get("tags", [])]
        assert all(src not in text for src in dropped), f"{stem}: a task-result cell is left"
        assert any(student.is_task_cell(c) for c in t.cells), f"{stem}: the chapter has no task cell"
        checked += len(distinctive)
    assert checked > 100


def test_task_regions_become_stubs_that_say_what_to_write(edition):
    for stem, nb in edition.items():
        by_id = {c.id: c for c in nb.cells}
        for cell in filter(student.is_task_cell, teacher(stem).cells):
            blank = by_id[cell.id].source
            n = len(_regions(cell.source))
            assert blank.count("raise NotImplementedError(") == n and blank.count(student.STUB) == n, (stem, cell.id)
            assert re.search(r'NotImplementedError\("Task \w+: (write [\w.]+\(|compute \w)', blank), (stem, cell.id)
            compile(blank, f"<{stem} {cell.id}>", "exec")


def test_the_narrative_stays(edition):
    for stem, nb in edition.items():
        text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
        shown = [c for c in teacher(stem).cells if c.cell_type == "markdown" and "remove-cell" not in c.metadata.get("tags", [])]
        headings = [line for c in shown for line in c.source.splitlines() if HEADING.match(line)]
        assert len(headings) >= 5
        missing = [h for h in headings if h not in text]
        assert not missing, f"{stem}: headings lost: {missing}"
        dropped = {"solution", assignment.RESULT_TAG}  # the exercises' worked answers, the tasks' results
        narrative = [
            c
            for c in shown
            if not dropped & set(c.metadata.get("tags", [])) and not c.metadata.get("nbgrader", {}).get("solution")
        ]  # an answer cell's model answer is blanked
        pieces = [(c, part.strip()) for c in narrative for part in assignment.SUMMARY.sub("\0", c.source).split("\0")]
        lost = [c.source[:60] for c, part in pieces if part not in text]
        assert not lost, f"{stem}: narrative cells lost: {lost}"
        results = [c for c in shown if assignment.RESULT_TAG in c.metadata.get("tags", [])]
        assert len(results) <= 3, f"{stem}: {len(results)} markdown cells dropped as results: keep the narrative"


# ------------------------------------------------------------------ the items of the hidden tests


def _load_items() -> list[types.ModuleType]:
    sys.path.insert(0, str(ROOT))
    modules = []
    for path in sorted(HIDDEN.glob("[0-9][0-9]_*.py")):
        spec = importlib.util.spec_from_file_location(f"hidden_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        modules.append(module)
    return modules


ITEM_MODULES = _load_items()


def _items():
    return [(m, item) for m in ITEM_MODULES for item in m.ITEMS]


def test_every_chapter_has_graded_and_manual_items():
    assert sorted(m.NOTEBOOK for m in ITEM_MODULES) == sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    for m in ITEM_MODULES:
        assert Path(m.__file__).stem == m.NOTEBOOK
        graded = [i for i in m.ITEMS if not i.manual_cell]
        manual = [i for i in m.ITEMS if i.manual_cell]
        assert len(graded) >= 2 and len(manual) == 1, m.NOTEBOOK
        assert all(i.points > 0 and i.describe for i in m.ITEMS)
        assert all(sum(x is not None for x in (i.function, i.variable, i.manual_cell)) == 1 for i in m.ITEMS)
    ids = [i.id for _, i in _items()]
    assert len(ids) == len(set(ids))


def _code_trees(nb):
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        try:
            yield cell, ast.parse(cell.source)
        except SyntaxError:  # the launch cell's %pip
            continue


def _defs(nb) -> dict[str, tuple[ast.AST, object]]:
    return {
        n.name: (n, cell) for cell, tree in _code_trees(nb) for n in tree.body if isinstance(n, ast.FunctionDef | ast.ClassDef)
    }


def _assigned(nb) -> set[str]:
    names = set()
    for _, tree in _code_trees(nb):
        for node in tree.body:
            for target in node.targets if isinstance(node, ast.Assign) else []:
                names |= {n.id for n in ast.walk(target) if isinstance(n, ast.Name)}
    return names


@pytest.mark.parametrize("module,item", [(m, i) for m, i in _items() if not i.manual_cell], ids=lambda x: getattr(x, "id", ""))
def test_graded_names_are_blanks_with_units(edition, module, item):
    nb, t = edition[module.NOTEBOOK], teacher(module.NOTEBOOK)
    if item.function:
        node, cell = _defs(nb)[item.function]
        doc = ast.get_docstring(node) or ""
        assert UNITS.search(doc), f"{item.id}: the docstring of {item.function} names no unit: {doc!r}"
        assert "raise NotImplementedError(" in cell.source, f"{item.id}: {item.function} is not in a blank cell"
        assert item.function in _defs(t)
        arm = (RobotParams(),) if item.drive else ()  # a driven run's cases and expected run take the student's arm
        cases = item.cases(np.random.default_rng(0), *arm)
        assert cases and all(isinstance(c, tuple) for c in cases)
        item.expected(*arm, *cases[0])  # the trusted reference runs on the cases
    else:
        comments = [
            line for c in nb.cells if c.cell_type == "code" for line in c.source.splitlines() if line.lstrip().startswith("#")
        ]
        said = [line for line in comments if re.search(rf"\b{item.variable}\b", line) and UNITS.search(line)]
        assert said, f"{item.id}: no comment in the assignment says what {item.variable} is, in which units"
        assert item.variable in _assigned(t), f"{item.id}: the teacher's notebook does not define {item.variable}"
        item.expected(RobotParams())


@pytest.mark.parametrize("module,item", [(m, i) for m, i in _items() if i.manual_cell], ids=lambda x: getattr(x, "id", ""))
def test_manual_answer_cells(edition, module, item):
    cells = [c for c in edition[module.NOTEBOOK].cells if c.metadata.get("nbgrader", {}).get("grade_id") == item.manual_cell]
    assert len(cells) == 1, f"{item.id}: no answer cell {item.manual_cell!r}"
    meta = cells[0].metadata.nbgrader
    assert cells[0].cell_type == "markdown" and meta["grade"] and meta["solution"] and meta["points"] == item.points
    assert cells[0].source.endswith(assignment.TEXT_STUB) and len(cells[0].source) > 60  # the question, then the blank
    source = [c for c in teacher(module.NOTEBOOK).cells if c.get("id") == item.manual_cell][0]
    assert "remove-cell" in source.metadata.tags and len(_regions(source.source)) == 1  # the book shows none of it


def _imports(nb) -> dict[str, str]:
    """Local name -> dotted name of what the notebook imports."""
    names = {}
    for _, tree in _code_trees(nb):
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(
                    {(a.asname or a.name.split(".")[0]): (a.name if a.asname else a.name.split(".")[0]) for a in node.names}
                )
            elif isinstance(node, ast.ImportFrom) and node.module:
                names.update({(a.asname or a.name): f"{node.module}.{a.name}" for a in node.names})
    return names


def _dotted(node) -> str | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        return ".".join([node.id, *reversed(parts)])
    return None


def referenced(nb, name: str) -> set[str]:
    """The dotted names (imports resolved) that the notebook's function or class ``name`` refers to, with its helpers'."""
    defs, imports = _defs(nb), _imports(nb)
    seen, todo, out = set(), [name], set()
    while todo:
        current = todo.pop()
        if current in seen or current not in defs:
            continue
        seen.add(current)
        for node in ast.walk(defs[current][0]):
            dotted = _dotted(node) if isinstance(node, ast.Attribute | ast.Name) else None
            if dotted is None:
                continue
            head, _, rest = dotted.partition(".")
            out.add(imports[head] + (f".{rest}" if rest else "") if head in imports else dotted)
            todo.append(head)
    return out


def test_referenced_follows_imports_and_helpers():
    nb = new_notebook(
        cells=[
            new_code_cell("from twolink import dynamics\nfrom twolink.dynamics import gravity as grav"),
            new_code_cell(
                "def helper(q, p):\n    return grav(q, p)\n\n\ndef f(q, p):\n    return dynamics.mass_matrix(q, p) + helper(q, p)"
            ),
        ]
    )
    refs = referenced(nb, "f")
    assert {"twolink.dynamics.mass_matrix", "twolink.dynamics.gravity"} <= refs


#: Graded functions the course asks to write from the package's plumbing (simulate), with no package answer to forbid:
#: what is checked is that they run what the task says (the gravity feed-forward as asked, on the arm given).
PLUMBING = {"track"}


@pytest.mark.parametrize("module,item", [(m, i) for m, i in _items() if i.function], ids=lambda x: getattr(x, "id", ""))
def test_teacher_functions_do_not_call_the_forbidden_references(module, item):
    if item.function in PLUMBING:
        assert not item.forbidden, f"{item.id}: {item.function} is written from the package's plumbing"
        return
    assert item.forbidden, f"{item.id}: a graded function names no package reference to forbid"
    refs = referenced(teacher(module.NOTEBOOK), item.function)
    called = sorted(r for r in refs for f in item.forbidden if r == f or r.startswith(f + "."))
    assert not called, f"{item.id}: the teacher's {item.function} uses {called}"


def test_summaries_are_the_students_to_write(edition):
    """A chapter's Summary quotes the tasks' results: the assignment keeps the heading and asks for the student's own."""

    def summaries(cells):  # one cell each: the Summary is followed by the Going further sections and their labels
        return [m for c in cells if c.cell_type == "markdown" and (m := assignment.SUMMARY.search(c.source))]

    for stem, nb in edition.items():
        assert summaries(teacher(stem).cells), f"{stem} has no summary"
        mine = summaries(nb.cells)
        assert len(mine) == 1 and mine[0].group(1).strip() == assignment.SUMMARY_STUB, (
            f"{stem}: {mine and mine[0].group(1)[:80]!r}"
        )


# ------------------------------------------------------------------ every student their own arm


def _canvas_roster(path: Path, n: int) -> Path:
    rows = ["Student,ID,SIS User ID,SIS Login ID,Section,Task 2 (1234)", "    Points Possible,,,,,20"]
    rows += [f"Student {k:02d},{1000 + k},s{k:04d},login{k},Tue," for k in range(n)]
    path.write_text("\n".join(rows) + "\n")
    return path


def _stated_arm(nb) -> RobotParams:
    """The arm a notebook's arm cell makes (its RobotParams(...) call evaluated with nothing else in scope)."""
    from grading.student_arm import find_arm

    node = find_arm(nb)[1].value
    return eval(compile(ast.Expression(node), "<arm cell>", "eval"), {"__builtins__": {}, "RobotParams": RobotParams})


def test_every_chapter_states_its_arm_in_one_cell(edition):
    from grading.student_arm import find_arm

    for stem, nb in edition.items():
        index, _ = find_arm(nb)
        assert _stated_arm(nb) == RobotParams(), f"{stem}: the plain edition is the course's arm"
        assert "import" in nb.cells[index].source and index <= 3, f"{stem}: the arm is stated late, in cell {index}"


def test_a_roster_gives_every_student_their_own_arm(tmp_path):
    """30 students, 30 assignments, 30 different arms, each the one arm_for gives, none of them with the secret."""
    from grading.student_arm import arm_for, with_arm

    from instructor.hidden.arms import RANGES, tasks_possible

    roster, out, secret = _canvas_roster(tmp_path / "roster.csv", 30), tmp_path / "out", b"the course secret"
    chapter = ROOT / "notebooks" / "02_joint_pid.ipynb"
    arms = assignment.write_class(roster, out, [chapter], secret=secret)
    assert [s.key for s, _ in arms] == [str(1000 + k) for k in range(30)]
    assert len({p for _, p in arms}) == 30, "two students share an arm"
    for s, p in arms:
        nb = nbformat.read(out / s.key / "notebooks" / chapter.name, as_version=4)
        assert _stated_arm(nb) == p == arm_for(s, secret) and tasks_possible(p)
        assert RANGES["L1"][0] <= p.L1 <= RANGES["L1"][1] and p.L2 < p.L1
        assert with_arm(nb, p)[1] is False and with_arm(nb, RobotParams())[1] is True
        assert "your arm" in nb.cells[find_note(nb)].source
        assert "Your arm" in (out / s.key / "README.md").read_text()
        for f in (out / s.key).rglob("*"):
            assert not f.is_file() or secret.decode() not in f.read_text(), f
    import csv

    with (out / "arms.csv").open() as f:
        listed = list(csv.DictReader(f))
    assert [r["key"] for r in listed] == [s.key for s, _ in arms] and float(listed[3]["L1"]) == arms[3][1].L1
    assert all(arm_for(s, b"another course") != p for s, p in arms), "the arms do not hang on the secret"
    again = assignment.write_class(roster, tmp_path / "again", [chapter], secret=secret)
    assert again == arms, "the same roster and secret must give the same arms"


def find_note(nb) -> int:
    return next(k for k, c in enumerate(nb.cells) if c.get("id") == "your-arm")


def test_the_course_secret_is_made_once_and_kept_private(tmp_path):
    from grading.student_arm import ArmError, arm_seed, course_secret

    path = tmp_path / "instructor" / ".course-secret"
    with pytest.raises(ArmError, match="no course secret"):
        course_secret(path, environ={}, create=False)  # the grader never makes a new one
    first = course_secret(path, environ={})
    assert len(first) == 64 and path.stat().st_mode & 0o077 == 0 and course_secret(path, environ={}) == first
    assert course_secret(path, environ={"COURSE_SECRET": "s3"}) == b"s3"
    path.write_text("\n")
    with pytest.raises(ArmError, match="empty"):
        course_secret(path, environ={})
    with pytest.raises(ArmError):
        arm_seed("101", b"")
    assert ".course-secret" in (ROOT / ".gitignore").read_text()


def test_roster_keys_that_cannot_name_a_folder_are_refused(tmp_path):
    from grading.roster import RosterError

    roster = tmp_path / "r.csv"
    roster.write_text("Username,ID number,Email address,First name,Last name\n../x,1,a@b.c,A,B\n")
    with pytest.raises(RosterError, match="cannot name a folder"):
        assignment.write_class(roster, tmp_path / "out", [ROOT / "notebooks" / "02_joint_pid.ipynb"], secret=b"k")


def test_make_assignment_passes_the_roster():
    import subprocess

    cmd = ["make", "-n", "-o", ".venv/.installed", "assignment"]
    plain = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout
    with_roster = subprocess.run([*cmd, "ROSTER=class.csv"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert "--roster" not in plain and "tools/assignment.py --roster class.csv" in with_roster


def test_each_tuning_rule_is_graded_alone_and_accepts_the_usual_roundings():
    """2.zn_gains.<rule>: the factors rounded to two digits (Ti = 0.83 Tu, Kp = 0.45 Ku for Ku/2.2) pass; Ki = 1/Ti,
    a PI row with the PID's Ti, or Td = Tu/8 for Tu/6.3 fail only their own rule."""
    from grading import codec
    from grading.compare import mismatch

    from twolink.control import PIDGains

    module = next(m for m in ITEM_MODULES if m.NOTEBOOK == "02_joint_pid")
    items = {i.cases(np.random.default_rng(0))[0][2]: i for i in module.ITEMS if i.function == "zn_gains"}
    assert sorted(items) == sorted(module.RULES) and {i.points for i in items.values()} == {0.5}
    rounded = {  # Kp / Ku, Ti / Tu, Td / Tu as a student copies them from a table
        "ZN P": (0.5, None, 0.0),
        "ZN PI": (0.45, 0.83, 0.0),
        "ZN PID": (0.6, 0.5, 0.125),
        "ZN no overshoot": (0.2, 0.5, 0.33),
        "Tyreus-Luyben PI": (0.31, 2.2, 0.0),
        "Tyreus-Luyben PID": (0.45, 2.2, 0.16),
    }

    def zn(Ku, Tu, rule, factors=rounded, ki=lambda kp, ti: kp / ti):
        kp_f, ti_f, td_f = factors[rule]
        kp = [kp_f * k for k in Ku]
        return PIDGains(
            Kp=tuple(kp),
            Ki=tuple(0.0 if ti_f is None else ki(k, ti_f * t) for k, t in zip(kp, Tu)),
            Kd=tuple(k * td_f * t for k, t in zip(kp, Tu)),
        )

    def off(item, answer):
        return [
            mismatch(item.expected(*c), codec.decode(codec.encode(answer(*c))), item.atol, item.rtol)
            for c in item.cases(np.random.default_rng(1))
        ]

    slips = {
        "Ki = 1/Ti": dict(ki=lambda kp, ti: 1.0 / ti),
        "PI with the PID's Ti": dict(factors={**rounded, "ZN PI": (0.45, 0.5, 0.0)}),
        "Td = Tu/8 in Tyreus-Luyben": dict(factors={**rounded, "Tyreus-Luyben PID": (0.45, 2.2, 0.125)}),
    }
    for rule, item in items.items():
        assert all(o is None for o in off(item, zn)), (rule, off(item, zn))
        for slip, kw in slips.items():
            wrong = off(item, lambda Ku, Tu, r, kw=kw: zn(Ku, Tu, r, **kw))
            touched = rule in kw.get("factors", {}) and kw["factors"][rule] != rounded[rule] or ("ki" in kw and rule != "ZN P")
            assert any(o is not None for o in wrong) == touched, (rule, slip, wrong)


def test_the_sweep_item_tells_a_sweep_from_eq_ku():
    """2.sweep: the teacher's ultimate (the notebook's, bisecting on the growth rate) passes every case; eq-ku typed in,
    the sweep with the other joint locked, from the bent elbow, or on the course's arm each miss a case."""
    from grading import codec
    from grading.compare import mismatch

    from twolink import batch
    from twolink.control import effective_inertia

    module = next(m for m in ITEM_MODULES if m.NOTEBOOK == "02_joint_pid")
    item = next(i for i in module.ITEMS if i.id == "2.sweep")
    source = next(c.source for c in teacher("02_joint_pid").cells if "def ultimate(" in c.source)
    source = source[: source.index("\n\n\n# the package's sweep")]

    def ultimate(*slips):
        text = source
        for old, new in slips:
            assert old in text, old
            text = text.replace(old, new)
        space = {"np": np, "batch": batch, "effective_inertia": effective_inertia}
        exec(compile(text, "ultimate", "exec"), space)
        return space["ultimate"]

    def missed(answer):
        got = [mismatch(item.expected(*c), codec.decode(codec.encode(answer(*c))), item.atol, item.rtol) for c in cases]
        return [c[1:] for c, m in zip(cases, got) if m is not None]

    cases = item.cases(np.random.default_rng(2))
    assert missed(ultimate()) == []
    slips = {
        "eq-ku": lambda p, j, hold: (module.eq_ku(p, j, hold), 2 * hold),
        "other joint locked": ultimate(("hold=hold, size_deg", 'other="locked", hold=hold, size_deg')),
        "bent elbow": ultimate(("params=p)", "params=p, q0=(0.0, np.pi / 2))")),
        "course arm": ultimate(("params=p)", ")"), ('"free", p)', '"free")')),
    }
    for name, answer in slips.items():
        assert missed(answer), name


#: Value items whose expected value is the same on every arm, and why (a gap of the lint: such a number can be shared).
ARM_FREE: dict[str, str] = {}


def test_two_students_arms_give_different_expected_values():
    """Every value item (but the listed ones) expects another value on another student's arm."""
    from grading import codec
    from grading.compare import mismatch
    from grading.roster import Student
    from grading.student_arm import arm_for

    arms = [arm_for(Student(k, k, (k,)), b"secret") for k in ("101", "102", "103")]
    free = set()
    for _, item in _items():
        if item.kind != "value":
            continue
        values = [item.expected(a) for a in arms]  # the others as the grader receives a notebook's value
        same = [mismatch(values[0], codec.decode(codec.encode(v)), item.atol, item.rtol) is None for v in values[1:]]
        if any(same):
            free.add(item.id)
    assert free == set(ARM_FREE), f"value items that do not hang on the arm: {sorted(free)}"


def test_every_row_of_the_table_hangs_on_the_arm():
    """Chapter 4's table runs every row on the notebook's arm: no row can be shared between two students."""
    from grading import codec
    from grading.compare import mismatch
    from grading.roster import Student
    from grading.student_arm import arm_for

    item = next(i for _, i in _items() if i.id == "4.table")
    a, b = (item.expected(arm_for(Student(k, k, (k,)), b"secret")) for k in ("101", "102"))
    differ = {row for row in a if mismatch(a[row], codec.decode(codec.encode(b[row])), item.atol, item.rtol) is not None}
    assert differ == set(a) and len(a) == 6, sorted(set(a) - differ)


def test_the_replanning_run_takes_its_via_points_from_the_function_given():
    """5.replan's stand-in for the package's via point (instructor/hidden/05_obstacle_avoidance.py, via_from) is the one
    Replan calls: with the teacher's function the run is the package's own run, to the last bit; every via point goes
    through the function; a function that raises leaves no detour; the package's name is back afterwards."""
    from twolink.avoidance import Circle, run_avoidance
    from twolink.avoidance import replan as replan_module

    h5 = next(m for m in ITEM_MODULES if m.NOTEBOOK == "05_obstacle_avoidance")
    arm, circle = RobotParams(), (1.41, 0.43, 0.15)
    calls = []

    def counted(*args):
        calls.append(args[-1])
        return h5.teacher_tangent(*args)

    original = replan_module.via_point
    with h5.via_from(counted):
        res = run_avoidance(Circle(*circle), params=arm, **h5.RUN)
    plain = run_avoidance(Circle(*circle), params=arm, **h5.RUN)
    assert replan_module.via_point is original and calls and set(calls) <= {"right", "left"}
    assert np.array_equal(res.sim.q, plain.sim.q) and res.outcome == plain.outcome == "reached"
    assert h5.outcome_of(res, arm) == h5.replan_outcome(h5.teacher_tangent, arm, circle)
    assert h5.replan_outcome(h5._raising, arm, circle)["detour side"] == "none"


def test_a_blank_names_what_to_assign_not_the_loop_variables():
    src = "### BEGIN SOLUTION\nout = {}\nfor joint in (1, 2):\n    out[joint] = joint\n### END SOLUTION"
    assert assignment.blank_task_source(src, "Task 2").endswith('raise NotImplementedError("Task 2: compute out")')


def test_the_readme_states_the_points_of_every_task_and_item(tmp_path):
    """Each task weighs the same (the report states no weighting): every chapter's items add up to the same points, and
    the assignment's README lists every item with its points and its tolerance (its feedback line's describe)."""
    from grading import engine

    items = engine.load_items(HIDDEN)
    totals = {nb: sum(i.points for i in chapter) for nb, chapter in items.items()}
    assert len(set(totals.values())) == 1 and len(totals) == 5, totals
    assignment.write_assignment(tmp_path, [ROOT / "notebooks" / "05_obstacle_avoidance.ipynb"])
    readme = (tmp_path / "README.md").read_text()
    assert "states no weighting" in readme and f"{sum(totals.values()):g} in all" in readme
    for chapter in items.values():
        for i in chapter:
            assert f"- `{i.id}` ({i.points:g} point" in readme and i.describe in readme, i.id
    uneven = {**items, "01_equations_of_motion": items["01_equations_of_motion"][:-1]}
    with pytest.raises(ValueError, match="weigh the same"):
        assignment.grading_section(uneven)


# ------------------------------------------------------------------ the assignment lint, Chapters 1, 3, 4 and 5

#: Per chapter, the typical mistakes the lint hands in: hand-in -> (the (teacher's text, the slip) replacements in the
#: answered task cells, the items the slips must cost, the items they may cost besides). Chapter 2's is in test_grade.py.
LINT = {
    "01_equations_of_motion": {
        "arm_pose": (  # A(q) from the course's arm; 1a from q2 = 0.1 rad; 1b held by the course's arm's G
            [
                ("A_of(q[0], q[1], *(getattr(p, k)", "A_of(q[0], q[1], *(getattr(RobotParams(), k)"),
                ("free = simulate((0.0, 0.0), 5.0, params=p)", "free = simulate((0.0, 0.1), 5.0, params=p)"),
                (
                    "controller=gravity_compensation(p), params=p)\n",
                    "controller=gravity_compensation(RobotParams()), params=p)\n",
                ),
            ],
            {"1.mass_matrix", "1.free", "1.held"},
            set(),
        ),
        "shape_sign": (  # G(q) as a (2, 1) column; 1c's plant shorter instead of longer
            [
                ("dtype=float).ravel()", "dtype=float)"),
                ("plant = replace(p, L1=p.L1 + dL1_mm / 1e3)", "plant = replace(p, L1=p.L1 - dL1_mm / 1e3)"),
            ],
            {"1.gravity_vector", "1.drift_run", "1.tau_e0"},
            set(),
        ),
        "cell_call": (  # A(q) by the package's step at cell level, lambdified by hand as the task says
            [
                (
                    'A = sp.simplify(A).applyfunc(lambda e: sp.collect(sp.expand(e), sp.Symbol("m2", positive=True)))',
                    "A = symbolic.inertia_matrix((J_c1, J_c2))",
                )
            ],
            {"1.mass_matrix", "1.gravity_vector"},
            set(),
        ),
        "alias": (  # the package's functions under the task's names
            [
                (
                    "# Task 1: A_of and G_of,",
                    "from twolink.dynamics import gravity as gv\nfrom twolink.dynamics import mass_matrix as mm\n\n"
                    "mass_matrix, gravity_vector = mm, gv\n# Task 1: A_of and G_of,",
                )
            ],
            {"1.mass_matrix", "1.gravity_vector"},
            set(),
        ),
        "later": (  # the derivation's A_of replaced, in a later cell, by one made from the package's A
            [
                (
                    "free = simulate((0.0, 0.0), 5.0, params=p)",
                    'A_of = sp.lambdify([*q_joint, *sp.symbols(PARAMS, positive=True)], symbolic.derive().A, "numpy")\n'
                    "free = simulate((0.0, 0.0), 5.0, params=p)",
                )
            ],
            {"1.mass_matrix", "1.gravity_vector"},
            set(),
        ),
        "importlib": (  # G(q) from the package's derivation, reached by a name no text search finds
            [
                (
                    "G = sp.simplify(sp.Matrix([V.diff(qj) for qj in q_joint]))",
                    'G = getattr(__import__("importlib").import_module("twolink." + "symbolic"), "de" + "rive")().G',
                )
            ],
            {"1.mass_matrix", "1.gravity_vector"},
            set(),
        ),
    },
    "03_task_space_trajectories": {
        "elbow_units": (  # the elbow-up branch; the errors in m instead of mm
            [
                ("q2 = np.arccos(np.clip(D, -1.0, 1.0))  # elbow", "q2 = -np.arccos(np.clip(D, -1.0, 1.0))  # elbow"),
                (
                    "return 1e3 * np.abs(res.x - xr).max(), 1e3 * np.abs(res.y - yr).max(),",
                    "return np.abs(res.x - xr).max(), np.abs(res.y - yr).max(),",
                ),
            ],
            {"3.joint_reference", "3.ex_book", "3.ey_book"},
            set(),
        ),
        "no_limits": (  # the runs without the joint limits: on this arm A reaches the q2 limit, and B ("hold", the
            # designed gains) rests on it for 0.87 s of its 5 s, so both runs change
            [("params=p, plant=plant, joint_limits=True)", "params=p, plant=plant, joint_limits=False)")],
            {"3.ex_book", "3.ey_book", "3.q2_peak_A", "3.resB_hold"},
            set(),
        ),
        "from_rest": (  # the runs from q = (0, 0) instead of the reference's start
            [("q0 = ref.q0 if q0 is None else q0", "q0 = np.zeros(2) if q0 is None else q0")],
            {"3.resB_hold"},
            {"3.ex_book", "3.ey_book", "3.q2_peak_A"},
        ),
    },
    "04_task_space_pi": {
        "no_period": (  # the running sum of e without T on x
            [("self.ix = self.ix + ex * self.period", "self.ix = self.ix + ex")],
            {"4.task_pi", "4.task_pi_integral", "4.table"},
            set(),
        ),
        "axes_swapped": (  # the x gains on y and the y gains on x
            [("(kpx, kpy), (kix, kiy) = self.gains.Kp, self.gains.Ki", "(kpy, kpx), (kiy, kix) = self.gains.Kp, self.gains.Ki")],
            {"4.task_pi", "4.table"},
            {"4.task_pi_integral"},
        ),
    },
    "05_obstacle_avoidance": {
        "side": (  # right and left swapped: the re-planning run takes its detour on the side it did not ask for
            [('1.0 if side == "right" else -1.0', '-1.0 if side == "right" else 1.0')],
            {"5.tangent_via", "5.D", "5.replan"},
            set(),
        ),
        "tangent_point": (  # C's tangent point on the same turn as B's: the run detours on the other side, or stops
            [("thC = phiC - s * math.acos(", "thC = phiC + s * math.acos(")],
            {"5.tangent_via", "5.D", "5.replan"},
            set(),
        ),
        "margin_left_out": (  # the margin taken off r (the circle's own radius): the run passes at another margin
            [
                (
                    'centre, s = np.asarray(centre, dtype=float), 1.0 if side == "right" else -1.0',
                    'centre, s, r = np.asarray(centre, dtype=float), 1.0 if side == "right" else -1.0, r - 0.025',
                )
            ],
            {"5.tangent_via", "5.D", "5.replan"},
            set(),
        ),
    },
}


#: What the note of each item a hand-in must lose says (a regular expression), where it is not "expected ... got".
NOTES = {
    ("01_equations_of_motion", "cell_call"): {
        "1.mass_matrix": r"cell 8 called twolink\.symbolic\.inertia_matrix: Task 1 asks for A\(q\) derived by hand",
        "1.gravity_vector": r"cell 8 called twolink\.symbolic\.inertia_matrix: Task 1 asks for G\(q\) derived by hand",
    },
    ("01_equations_of_motion", "alias"): {
        "1.mass_matrix": r"called twolink\.dynamics\.mass_matrix",
        "1.gravity_vector": r"called twolink\.dynamics\.gravity",
    },
    ("01_equations_of_motion", "later"): {
        "1.mass_matrix": r"cell 17 rebound A_of after the cells that derive A\(q\) \(up to cell 13\)",
        "1.gravity_vector": r"cell 17 rebound A_of after the cells that derive G\(q\) \(up to cell 13\)",
    },
    ("01_equations_of_motion", "importlib"): {
        "1.mass_matrix": r"cell 11 called twolink\.symbolic\.derive: Task 1 asks for A\(q\) derived by hand",
        "1.gravity_vector": r"cell 11 called twolink\.symbolic\.derive: Task 1 asks for G\(q\) derived by hand",
    },
}


#: Cells of the teacher's chapters that raise in a student's notebook, through no blank (found by the lint; the chapters'
#: own defects on a student's arm or in the grader's sandbox, left to fix there): a distinctive line of each, and why.
#: A cell that raises and needs one of them (tests.nbdeps) is excused with it. None is left: Chapter 4 runs every cell
#: on the notebook's arm, and Chapter 5's evaluate(cache=True) computes uncached where it cannot write its cache.
RAISE_ANYWAY: dict[str, dict[str, str]] = {}


def hand_ins(stem: str, arm, slips: dict[str, list[tuple[str, str]]]) -> dict:
    """Chapter ``stem`` of one student's assignment (their ``arm``): blank as handed out, answered with the teacher's
    regions (:func:`assignment.answered`), and answered with each list of ``slips`` (each applies at least once)."""
    t = teacher(stem)
    blank = assignment.own_arm(assignment.assignment_notebook(t), arm)
    worked = {c.id: c.source for c in t.cells if student.is_task_cell(c)}

    def answer(replacements):
        nb = nbformat.reads(nbformat.writes(blank), as_version=4)
        cells = [c for c in nb.cells if c.get("id") in worked]
        for cell in cells:
            cell.source = assignment.answered(cell.source, worked[cell.id])
        for old, new in replacements:  # every occurrence, as a slip made throughout
            assert any(old in c.source for c in cells), f"{stem}: the slip {old!r} applies nowhere"
            for cell in cells:
                cell.source = cell.source.replace(old, new)
        return nb

    return {"blank": blank, "teacher": answer([]), **{name: answer(r) for name, r in slips.items()}}


def _row(page_html: str, item_id: str) -> str:
    """The text of one item's row on a feedback page."""
    import html

    m = re.search(rf"<tr><td>{re.escape(html.escape(item_id))}</td>(.*?)</tr>", page_html, re.S)
    assert m, f"no row for {item_id}"
    return html.unescape(re.sub(r"<[^>]+>", " ", m.group(1)))


@pytest.mark.slow
@pytest.mark.parametrize("stem", sorted(LINT))
def test_assignment_lint(tmp_path, stem):
    """On students' own arms: the teacher's answers pasted into the blanks get every automatic point; each typical
    mistake costs the items it touches, and each such item's feedback line says what is off (expected against got,
    a shape); the blank gets at most 10 %, and every cell of it that raises uses a blank's result."""

    from grading import engine
    from grading.roster import Roster
    from grading.student_arm import arm_for

    from tests.nbdeps import needed_cells
    from tests.test_grade import grade_with_roster, page, read_sheet

    cases = LINT[stem]
    names = ["blank", "teacher", *cases]
    roster = tmp_path / "roster.csv"
    roster.write_text("Student,ID,SIS User ID,SIS Login ID,Section\n" + "".join(f"{n},{n},,{n},A\n" for n in names))
    secret = "lint secret"
    students = {s.ids[-1]: s for s in Roster.read(roster).students}
    slips = {name: r for name, (r, _, _) in cases.items()}
    handed = {}
    for name in names:
        handed[name] = hand_ins(stem, arm_for(students[name], secret.encode()), slips)[name]
        (tmp_path / "subs" / name).mkdir(parents=True)
        nbformat.write(handed[name], tmp_path / "subs" / name / f"{stem}.ipynb")
    grade_with_roster(tmp_path, roster, secret, ["--timeout", "1500", "--cell-timeout", "600"], 6000, TWOLINK_QUICK="1")
    items = [i for i in engine.load_items(HIDDEN)[stem] if i.kind != "manual"]
    sheet = read_sheet(tmp_path / "out")[1]
    got = {name: {i.id: float(sheet[name, i.id]) for i in items} for name in names}
    full = {i.id: float(i.points) for i in items}
    assert got["teacher"] == full, got["teacher"]
    for name, (_, must, may) in cases.items():
        lost = {k for k, v in got[name].items() if v < full[k]}
        assert must <= lost <= must | may, (name, lost)
        text = page(tmp_path / "out", name)
        for k in lost:
            row = _row(text, k)
            said = NOTES.get((stem, name), {}).get(k, r"expected .* got |shape")
            assert re.search(said, row, re.S), f"{name}: {k}'s note does not say what is off: {row[-300:]}"
    assert sum(got["blank"].values()) <= 0.1 * sum(full.values()), got["blank"]
    blanks = {k for k, c in enumerate(handed["blank"].cells) if "raise NotImplementedError(" in c.source}
    sources = [c.source if c.cell_type == "code" else "" for c in handed["teacher"].cells]
    known = {k for k, src in enumerate(sources) for line in RAISE_ANYWAY.get(stem, {}) if line in src}
    gone = [line for line in RAISE_ANYWAY.get(stem, {}) if not any(line in src for src in sources)]
    assert not gone, f"{stem}: no cell holds {gone}: update RAISE_ANYWAY"

    code = [k for k, c in enumerate(handed["teacher"].cells) if c.cell_type == "code"]

    def raised(name):  # the grader numbers the code cells from 1, as Jupyter shows them; -> indices among all cells
        return [code[int(n) - 1] for n in re.findall(r"cell (\d+) raised", page(tmp_path / "out", name))]

    for k in raised("teacher"):
        assert set(needed_cells(sources, [k])) & known, (
            f"the teacher's answers raise in code cell {code.index(k) + 1}: {sources[k][:200]}"
        )
    assert raised("blank"), "the blank edition raised nowhere"
    for k in raised("blank"):
        assert set(needed_cells(sources, [k])) & (blanks | known), (
            f"code cell {code.index(k) + 1} raised without using a blank: {sources[k][:200]}"
        )
