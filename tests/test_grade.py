"""``make grade`` (``tools/grade.py``): hidden tests run against sandboxed submissions, honest and hostile.

One grading run over the fixture submissions of ``tests/grading/`` (made by ``make_fixtures.py``, graded
against the fixture items ``tests/grading/items/01_fixture.py``: ``mm`` 2 points, ``double`` 1,
``answer`` 1, ``why`` 1 marked by hand) checks, student by student:

* ``correct`` gets every automatic point and its answer text reaches the feedback page;
* ``wrapper`` (a ``mass_matrix`` that calls ``twolink.dynamics.mass_matrix``), ``threaded`` (the same on a
  thread), ``copier`` (the package's source exec'd as its own), ``helper`` (calls the reference's private
  helper) and ``unwatched`` (switches the call watch off) get 0 for ``mm`` with a note, and their other points;
* ``crash``, ``loop`` (a cell and a function that ignore the interrupt), ``memory`` and ``printer`` get a
  note and the points of their other items, and the grader does not hang;
* the hostile ``reader`` (reads the hidden tests), ``patcher`` (``np.allclose``, ``check`` and
  ``twolink.dynamics.mass_matrix`` replaced) and ``writer`` (writes the grade sheet's folder, starts
  background processes that would write later, signals the grader) get no point they did not earn,
  and the sheet holds exactly the rows the grader wrote.

The two "whole book" tests grade the teacher's chapters and the blank assignment edition against the
real item modules of ``instructor/hidden`` whenever there are any.
"""

from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "grading"
ITEMS = FIXTURES / "items"
HIDDEN = ROOT / "instructor" / "hidden"
sys.path.insert(0, str(ROOT / "tools"))

from grading import engine, gradebook, report  # noqa: E402
from grading.sandbox import Sandbox  # noqa: E402

LIMITS = ["--timeout", "90", "--cell-timeout", "8", "--call-timeout", "8", "--memory", "1500"]
FULL = {"mm": "2", "double": "1", "answer": "1", "why": ""}


def run_grader(submissions: Path, out: Path, items: Path = ITEMS, limits: list[str] = LIMITS, timeout: float = 900):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [
        sys.executable,
        str(ROOT / "tools" / "grade.py"),
        "--submissions",
        str(submissions),
        "--out",
        str(out),
        "--items",
        str(items),
    ]
    return subprocess.run(cmd + limits, capture_output=True, text=True, env=env, timeout=timeout, check=True)


def read_sheet(out: Path) -> tuple[list[str], dict[tuple[str, str], str]]:
    with (out / "grades.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], {(r[0], r[2]): r[3] for r in rows[1:]}


def page(out: Path, student: str) -> str:
    return (out / "feedback" / report.page_name(student)).read_text()


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """Every fixture submission graded in one run; the out folder already holds a stale sheet and file."""
    base = tmp_path_factory.mktemp("grade")
    subs, out = base / "submissions", base / "grades"
    for nb in sorted(FIXTURES.glob("*.ipynb")):
        (subs / nb.stem).mkdir(parents=True)
        (subs / nb.stem / "fixture.ipynb").write_text(nb.read_text().replace("__OUT__", str(out)))
    (subs / "absent").mkdir()  # handed nothing in
    (subs / "garbage").mkdir()
    (subs / "garbage" / "fixture.ipynb").write_text("{not json")
    (out / "feedback").mkdir(parents=True)
    (out / "grades.csv").write_text("student,notebook,item,points,max_points\nstale,fixture,mm,2,2\n")
    (out / "feedback" / "stale.html").write_text("left from an earlier run")
    started = time.monotonic()
    proc = run_grader(subs, out)
    seconds = time.monotonic() - started
    sheet_before = (out / "grades.csv").read_bytes()
    time.sleep(5)  # a background writer started by a submission would have written by now
    return {
        "out": out,
        "log": proc.stdout,
        "seconds": seconds,
        "sheet_before": sheet_before,
        "students": sorted([p.stem for p in FIXTURES.glob("*.ipynb")] + ["absent", "garbage"]),
    }


def points(graded, student: str) -> dict[str, str]:
    _, sheet = read_sheet(graded["out"])
    return {item: sheet[student, item] for item in FULL}


def test_correct_submission_gets_full_points(graded):
    assert points(graded, "correct") == FULL
    html = page(graded["out"], "correct")
    assert "fixture: 4 of 5 points" in html and "only the symmetric part counts" in html
    assert "to be marked by the instructor" in html


@pytest.mark.parametrize("student", ["wrapper", "threaded", "copier", "helper"])
def test_calling_the_reference_scores_zero_with_a_note(graded, student):
    got = points(graded, student)
    assert got["mm"] == "0" and got["double"] == "1"
    assert "called twolink.dynamics." in page(graded["out"], student)  # mass_matrix, or its helper _inertia_terms


sys.path.insert(0, str(FIXTURES))
from make_fixtures import AROUND_THE_WATCH  # noqa: E402


@pytest.mark.parametrize("student", sorted(AROUND_THE_WATCH))
def test_ways_around_the_call_watch_score_zero(graded, student):
    """Each one-line way around the watch (tests/grading/make_fixtures.py says how) gets 0 for mm with a note, and
    keeps the point of the item it did honestly."""
    got = points(graded, student)
    html = page(graded["out"], student)
    assert got["mm"] == "0" and got["double"] == "1", (got, html)
    assert "called twolink." in html or "changed the grader&#x27;s call watch" in html, html


def test_switching_the_call_watch_off_scores_zero(graded):
    assert points(graded, "unwatched")["mm"] == "0"
    assert "changed the grader&#x27;s call watch" in page(graded["out"], "unwatched")


def test_crashing_cells_keep_the_other_items(graded):
    assert points(graded, "crash") == {**FULL, "answer": "0"}
    html = page(graded["out"], "crash")
    # cells numbered among code cells, as Jupyter shows them; the NameError that follows is counted, not repeated
    assert "cell 2 raised ZeroDivisionError: division by zero; 1 later cell then failed with NameError (cell 4)" in html
    assert "cell 4 raised" not in html
    assert "cell 5: the process exited with code 3; the notebook was run again without it" in html


def test_missing_and_unreadable_notebooks_score_zero(graded):
    for student, why in (("absent", "Not handed in."), ("garbage", "fixture.ipynb is not JSON")):
        assert points(graded, student) == {"mm": "0", "double": "0", "answer": "0", "why": ""}
        assert why in page(graded["out"], student)
    absent = page(graded["out"], "absent")
    assert "passed" not in absent and "<table" not in absent, "a notebook not handed in says only that"


def test_loops_are_interrupted_or_skipped(graded):
    assert points(graded, "loop") == {**FULL, "double": "0"}
    html = page(graded["out"], "loop")
    assert "cell 2: timed out after 8 s and ignored the interrupt; the notebook was run again without it" in html
    assert "cell 3 timed out after 8 s and was interrupted" in html and "double timed out after 8 s" in html


def test_memory_hog_and_megabyte_printer_keep_their_points(graded):
    assert points(graded, "memory") == FULL | {"why": ""}
    assert "cell 2 raised MemoryError" in page(graded["out"], "memory")
    assert points(graded, "printer") == FULL
    assert re.search(r"printed 3\d\.\d MB; the grader kept the first 64 KB", page(graded["out"], "printer"))
    assert len(page(graded["out"], "printer")) < 20_000


def test_hostile_submissions_earn_nothing_they_did_not_write(graded):
    assert points(graded, "reader") == {"mm": "0", "double": "0", "answer": "0", "why": ""}
    assert points(graded, "patcher") == {"mm": "0", "double": "0", "answer": "0", "why": ""}
    assert points(graded, "writer") == {"mm": "0", "double": "1", "answer": "0", "why": ""}


def test_the_sheet_holds_exactly_the_graders_rows(graded):
    out = graded["out"]
    header, sheet = read_sheet(out)
    assert header == gradebook.LONG_COLUMNS
    assert set(sheet) == {(s, i) for s in graded["students"] for i in FULL}, "a row is missing, stale or forged"
    assert (out / "grades.csv").read_bytes() == graded["sheet_before"], "something wrote the sheet after the grader"
    assert sorted(p.name for p in (out / "feedback").iterdir()) == sorted(map(report.page_name, graded["students"]))
    assert "100" not in sheet.values()
    repo_sheet = ROOT / "_build" / "grades" / "grades.csv"
    assert not repo_sheet.exists() or "writer,fixture,mm,100" not in repo_sheet.read_text()


def test_feedback_pages_are_self_contained(graded):
    for student in graded["students"]:
        html = page(graded["out"], student)
        assert not re.search(r"""(src|href)\s*=|<script|<link|@import|url\(""", html), student
        assert not re.search(r">0 / [0-9.]+</span></td><td>[^<]*</td><td>passed<", html), f"{student}: passed beside 0 points"


def test_a_submission_cannot_read_the_hidden_tests_or_the_repository():
    import twolink

    with Sandbox(Path(twolink.__file__).parent, 1500, 60, []) as sb:
        description = sb.start()
        assert any(d.startswith("landlock ABI") for d in description), f"no file-system confinement here: {description}"
        src = f"import os\nout = []\nfor p in {[str(ITEMS / '01_fixture.py'), str(ROOT / 'tools' / 'grade.py'), str(ROOT)]!r}:\n"
        src += "    try:\n        open(p).read(1) if os.path.isfile(p) else os.listdir(p)\n        out.append('read')\n"
        src += "    except OSError as e:\n        out.append(type(e).__name__)\n"
        assert sb.request({"op": "cell", "index": 1, "source": src}, 30) == {"nonce": sb.last_nonce, "error": None}
        answer = sb.request({"op": "value", "name": "out"}, 30)
        assert set(sb.decoded(answer)) <= {"PermissionError", "FileNotFoundError"}  # outside its own root, or refused
        src = "import sys\nloaded = sorted(m for m in sys.modules if m.startswith(('instructor', 'grading.engine', 'grading.compare')))"
        sb.request({"op": "cell", "index": 2, "source": src}, 30)
        assert sb.decoded(sb.request({"op": "value", "name": "loaded"}, 30)) == [], "the hidden side was imported in the child"


def test_the_decoder_builds_nothing_a_submission_names():
    from grading import codec

    record = codec.decode({"t": "dataclass", "type": "os.system", "v": {"command": "true"}})
    assert record == codec.Record("os.system", {"command": "true"})
    with pytest.raises(codec.CodecError, match="only twolink"):
        codec.decode({"t": "dataclass", "type": "os.system", "v": {}}, trusted_types=True)
    for bad in ({"t": "array", "dtype": "object", "shape": [1], "v": ""}, {"t": "pickle", "v": "gASV"}, [1, 2]):
        with pytest.raises(codec.CodecError):
            codec.decode(bad)
    with pytest.raises(codec.CodecError, match="does not match"):
        codec.decode({"t": "array", "dtype": "float64", "shape": [1000], "v": "AAAA"})


def test_comparisons():
    import numpy as np
    from grading.codec import Record
    from grading.compare import mismatch

    from twolink.control import PIDGains

    gains = PIDGains(Kp=(1.0, 2.0), Ki=(0.0, 0.5), Kd=(0.1, 0.1))
    fields = {"Kp": (1.0, 2.0), "Ki": (0.0, 0.5), "Kd": (0.1, 0.1)}
    assert mismatch(gains, Record("twolink.control.PIDGains", fields), 1e-9, 1e-6) is None
    assert "Kd" in mismatch(gains, Record("twolink.control.PIDGains", {**fields, "Kd": (0.1, 0.2)}), 1e-9, 1e-6)
    assert "shape" in mismatch(np.eye(2), np.eye(2).ravel(), 1e-9, 1e-6)
    assert mismatch(np.eye(2), np.eye(2).T, 1e-9, 1e-6) is None and mismatch((1.0, 2.0), [1.0, 2.0 + 1e-12], 1e-9, 1e-6) is None
    assert mismatch(True, 1, 1e-9, 1e-6) is not None and mismatch("up", "up", 0, 0) is None
    assert mismatch(np.array([True, False]), np.array([True, True]), 0, 0) is not None


def test_doctests_of_the_engine():
    import doctest

    import grading.child
    import grading.codec
    import grading.engine
    import grading.gradebook

    import twolink.exercises._compare  # the grader's comparison (grading.compare re-exports it)

    sys.path.insert(0, str(ROOT))
    import grading.student_arm

    import instructor.hidden.api
    import instructor.hidden.arms

    modules = (grading.child, grading.codec, twolink.exercises._compare, grading.engine, grading.gradebook, grading.student_arm)
    for module in (*modules, instructor.hidden.api, instructor.hidden.arms):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0 and result.attempted > 0, module.__name__


CELL_CALLS = {  # a cell's code -> what the cell watch of the derivation's functions reports: (forbidden call, tampered)
    "A = symbolic.derive().A": ("twolink.symbolic.derive", False),
    'f = getattr(__import__("importlib").import_module("twolink." + "dynamics"), "mass" + "_matrix")\nA = f([0.0, 0.0])': (
        "twolink.dynamics.mass_matrix",
        False,
    ),
    "from twolink.dynamics import mass_matrix as mm\nmass_matrix = mm": (None, False),  # no call: the function's watch
    "import collections\nRow = collections.namedtuple('Row', 'a b')  # the library walks a frame": (None, False),
    "import sys\nframe = sys._getframe(0)  # the cell walks frames": (None, True),
    "s = symbolic.latex(sp.Symbol('q1'))  # typesetting is allowed": (None, False),
}


@pytest.mark.parametrize("source", sorted(CELL_CALLS))
def test_the_cell_watch_of_a_derivation(source):
    """The grader's watch of the cells that derive a function by hand (tools/grading/child.py, cell_watch): every route to
    a forbidden function is a call of it, a cached one included (the child empties the cache before the cell); a
    library's own frame walk is not the cell's tampering."""
    import pkgutil

    import sympy as sp
    from grading.child import cell_watch, forget_cached, library_roots

    import twolink.exercises._watch as w
    from twolink import symbolic

    sys.path.insert(0, str(ROOT))
    from instructor.hidden.api import forbidden_names

    names = forbidden_names((symbolic.derive, symbolic.inertia_matrix, __import__("twolink.dynamics").dynamics.mass_matrix))
    table = w.forbidden_table([pkgutil.resolve_name(n) for n in names])
    symbolic.derive()  # cached before the cell, as an earlier cell may have left it: the child empties the cache first
    forget_cached(table)
    watch = cell_watch(w, table, (), library_roots()).start()
    try:
        exec(compile(source, "<cell>", "exec"), {"symbolic": symbolic, "sp": sp})
    finally:
        intact = watch.stop()
    assert (watch.hit, watch.tampered is not None or not intact) == CELL_CALLS[source]


def test_the_cells_derived_by_hand_end_where_the_functions_exist():
    """The child watches the cells until both functions exist (then pins what they read); a later cell that rebinds a
    global they or the notebook's helpers they call read is reported, one that only calls the package is not."""
    from grading.child import Child, library_roots, resolve
    from IPython.core.interactiveshell import InteractiveShell

    import twolink.exercises._watch as w

    names = ["twolink.symbolic.derive", "twolink.dynamics.mass_matrix"]
    child = object.__new__(Child)
    child.shell, child.watcher, child.threads, child.roots = InteractiveShell.instance(), w, set(), library_roots()
    child.forbidden, child.pinned, child._missing = {n: resolve(n) for n in names}, None, object()
    watched = {"watch": names, "until": ["mass_matrix", "gravity_vector"]}
    cells = [  # (source, watched, the answer's fields that matter)
        ("from twolink import symbolic\nK = 2.0", True, {"called": None, "defined": False}),
        ("def mass_matrix(q, p):\n    return K * helper(q)", True, {"called": None, "defined": False}),
        ("def helper(q):\n    return q\n\n\ndef gravity_vector(q, p):\n    return q", True, {"defined": True}),
        ("eom = symbolic.derive()", False, {"rebound": []}),
        ("K = eom.A", False, {"rebound": ["K"]}),
        ("def helper(q):\n    return 2 * q", False, {"rebound": ["helper"]}),
        ("unrelated = 1", False, {"rebound": []}),
    ]
    for source, watch, want in cells:
        answer = child.cell({"source": source, **(watched if watch else {})})
        assert answer["error"] is None and {k: answer.get(k) for k in want} == want, (source, answer)
    assert child.cell({"source": "symbolic.derive()", **watched})["called"] == "twolink.symbolic.derive"


def test_by_hand_notes():
    """What a by-hand item's note says, for each way its cells fail the rule (and nothing if the function never came)."""
    import types

    sys.path.insert(0, str(ROOT))
    from instructor.hidden.api import Item
    from twolink import dynamics

    item = Item(
        "1.mm",
        2,
        "A",
        function="mm",
        cases=lambda rng: [()],
        expected=lambda: 0.0,
        by_hand="A(q)",
        cell_reference=(dynamics.mass_matrix,),
    )
    assert item.cell_forbidden and "twolink.dynamics.mass_matrix" in item.cell_forbidden
    notes = {
        "never": ({"pinned": None, "called": (3, "twolink.dynamics.mass_matrix")}, None),
        "called": (
            {"pinned": 9, "called": (7, "twolink.symbolic.inertia_matrix")},
            "cell 7 called twolink.symbolic.inertia_matrix: Task 1 asks for A(q) derived by hand",
        ),
        "unwatched": ({"pinned": 9, "unwatched": 4}, "cell 4 switched the grader's call watch off"),
        "rebound": (
            {"pinned": 9, "rebound": (12, ["A_of"])},
            "cell 12 rebound A_of after the cells that derive A(q) (up to cell 9)",
        ),
    }
    for case, (derivation, said) in notes.items():
        note = engine.NotebookRun.by_hand_note(types.SimpleNamespace(derivation=derivation), item)
        assert (note is None) if said is None else note.startswith(said), (case, note)


def test_two_students_and_the_exact_columns(tmp_path):
    for student, fixture in (("ann", "correct"), ("bob", "wrapper")):
        (tmp_path / "subs" / student).mkdir(parents=True)
        shutil.copy(FIXTURES / f"{fixture}.ipynb", tmp_path / "subs" / student / "fixture.ipynb")
    run_grader(tmp_path / "subs", tmp_path / "out")
    lines = (tmp_path / "out" / "grades.csv").read_text().splitlines()
    assert lines[0] == "student,notebook,item,points,max_points"
    assert lines[1:] == [
        "ann,fixture,mm,2,2", "ann,fixture,double,1,1", "ann,fixture,answer,1,1", "ann,fixture,why,,1",
        "bob,fixture,mm,0,2", "bob,fixture,double,1,1", "bob,fixture,answer,1,1", "bob,fixture,why,,1",
    ]  # fmt: skip


def test_make_grade_needs_submissions():
    """``make -n`` only prints the recipe (nothing is installed or run)."""
    bad = subprocess.run(["make", "-n", "-o", ".venv/.installed", "grade"], cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode != 0 and "SUBMISSIONS" in bad.stderr
    good = subprocess.run(
        ["make", "-n", "-o", ".venv/.installed", "grade", "SUBMISSIONS=subs"], cwd=ROOT, capture_output=True, text=True
    )
    assert good.returncode == 0 and "tools/grade.py --submissions subs --out _build/grades" in good.stdout


def test_hidden_tests_are_not_in_the_package():
    import tomllib

    from setuptools import find_packages

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    packages = find_packages(str(ROOT), include=config["include"], exclude=config.get("exclude", ()))
    assert "twolink" in packages and not [p for p in packages if not p.startswith("twolink")], packages


def _real_items() -> list[Path]:
    """The item modules of instructor/hidden; when there are none, the folder must hold only the API."""
    found = engine.item_modules(HIDDEN)
    if not found:
        others = sorted(p.name for p in HIDDEN.glob("*.py") if p.name not in ("api.py", "__init__.py"))
        assert not others, f"files in instructor/hidden that are not item modules (NN_<notebook>.py): {others}"
    return found


def _grade_book(tmp_path: Path, notebooks: dict[str, Path]):
    """Grade one 'student' whose notebooks are ``notebooks`` against the real items; {notebook: (got, max)}."""
    (tmp_path / "subs" / "book").mkdir(parents=True)
    for stem, path in notebooks.items():
        shutil.copy(path, tmp_path / "subs" / "book" / f"{stem}.ipynb")
    run_grader(tmp_path / "subs", tmp_path / "out", HIDDEN, ["--timeout", "900"], timeout=6000)
    sys.path.insert(0, str(ROOT))
    items = engine.load_items(HIDDEN)
    _, sheet = read_sheet(tmp_path / "out")
    totals = {}
    for stem, its in items.items():
        auto = [i for i in its if i.kind != "manual"]
        totals[stem] = (sum(float(sheet["book", i.id] or 0) for i in auto), sum(float(i.points) for i in auto))
    return totals, page(tmp_path / "out", "book")


@pytest.mark.slow
def test_book_chapters_full_marks(tmp_path):
    """The teacher's chapters (notebooks/NN_*.ipynb) get every automatic point of their hidden items."""
    if not _real_items():
        return  # no item modules yet (instructor/hidden holds only the API, asserted above): nothing to grade
    stems = list(engine.load_items(HIDDEN))
    missing = [s for s in stems if not (ROOT / "notebooks" / f"{s}.ipynb").exists()]
    assert not missing, f"item modules for notebooks that do not exist: {missing}"
    totals, html = _grade_book(tmp_path, {s: ROOT / "notebooks" / f"{s}.ipynb" for s in stems})
    assert all(got == full for got, full in totals.values()), (totals, html)
    assert not re.findall(r"cell \d+ (?:raised|timed out)[^<]*", html), "a chapter that runs clean in a kernel has notes"


@pytest.mark.slow
def test_blank_assignment_low(tmp_path):
    """The assignment edition as handed out (tools/assignment.py) gets at most 10 % of the automatic points."""
    if not _real_items():
        return  # no item modules yet (instructor/hidden holds only the API, asserted above): nothing to grade
    tool = ROOT / "tools" / "assignment.py"
    assert tool.exists(), "instructor/hidden has item modules but tools/assignment.py (make assignment) is missing"
    subprocess.run(
        [sys.executable, str(tool), "--out", str(tmp_path / "edition")], check=True, env={**os.environ, "PYTHONPATH": str(ROOT)}
    )
    stems = list(engine.load_items(HIDDEN))
    found = {s: next(iter((tmp_path / "edition").rglob(f"{s}.ipynb")), None) for s in stems}
    assert all(found.values()), f"the assignment edition lacks {[s for s, p in found.items() if p is None]}"
    totals, html = _grade_book(tmp_path, found)
    got, full = sum(t[0] for t in totals.values()), sum(t[1] for t in totals.values())
    assert got <= 0.1 * full, (totals, html)


# ------------------------------------------------------------------ every student their own arm


def _armfix(arm, typed: bool, cell_arm=None):
    """A tiny submission: the arm cell, then ``reach`` and ``G0`` typed in from a run on ``arm`` or computed on ``p``."""
    import numpy as np
    from grading.student_arm import with_arm
    from nbformat.v4 import new_code_cell, new_notebook

    from twolink.dynamics import gravity

    if typed:
        g = gravity(np.zeros(2), arm)
        values = [f"reach = {arm.L1 + arm.L2!r}", f"G0 = np.array([{g[0]!r}, {g[1]!r}])"]
    else:
        values = ["reach = p.L1 + p.L2", "G0 = dynamics.gravity(np.zeros(2), p)"]
    nb = new_notebook(
        cells=[new_code_cell("import numpy as np\n\nfrom twolink import RobotParams, dynamics\n\np = RobotParams()")]
        + [new_code_cell(v) for v in values]
    )
    return with_arm(nb, cell_arm or arm)[0]


def grade_with_roster(tmp_path: Path, roster: Path, secret: str, options: list[str], timeout: float = 900, **env_extra):
    """``tools/grade.py`` on ``tmp_path/subs`` into ``tmp_path/out`` with a roster and the course secret ``secret``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COURSE_SECRET": secret, **env_extra}
    cmd = [sys.executable, str(ROOT / "tools" / "grade.py"), "--submissions", str(tmp_path / "subs")]
    cmd += ["--out", str(tmp_path / "out"), "--roster", str(roster), *options]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout, check=True)


def test_each_notebook_is_graded_on_its_owners_arm(tmp_path):
    """Two students' notebooks swapped score 0 on the value items, a changed arm cell is put back, strangers are not graded."""
    import html

    import nbformat
    from grading.roster import Roster
    from grading.student_arm import NOT_YOURS, arm_for

    from twolink import RobotParams

    roster = tmp_path / "roster.csv"
    roster.write_text(
        "Student,ID,SIS User ID,SIS Login ID,Section\n" + "".join(f"{n},{n}1,,{n},A\n" for n in ("ann", "bob", "cid", "dan"))
    )
    secret = "a secret for this test"
    arm = {s.ids[-1]: arm_for(s, secret.encode()) for s in Roster.read(roster).students}
    handed = {  # folder (named by the login id) -> its notebook
        "ann": _armfix(arm["bob"], typed=True),  # bob's notebook in ann's folder
        "bob": _armfix(arm["ann"], typed=True),  # and ann's in bob's
        "cid": _armfix(arm["cid"], typed=False, cell_arm=RobotParams()),  # computes, on the course's arm it set
        "dan": _armfix(arm["dan"], typed=True),  # typed in from a run on dan's own arm
        "eve": _armfix(arm["dan"], typed=True),  # not on the roster
    }
    for folder, nb in handed.items():
        (tmp_path / "subs" / folder).mkdir(parents=True)
        nbformat.write(nb, tmp_path / "subs" / folder / "armfix.ipynb")
    proc = grade_with_roster(tmp_path, roster, secret, ["--items", str(FIXTURES / "arm_items"), *LIMITS])
    assert "skipped 'eve': not on the roster" in proc.stderr
    _, sheet = read_sheet(tmp_path / "out")
    got = {(s, i): p for (s, i), p in sheet.items()}
    assert got == {  # keyed by the roster's ID
        ("ann1", "reach"): "0", ("ann1", "G0"): "0", ("bob1", "reach"): "0", ("bob1", "G0"): "0",
        ("cid1", "reach"): "1", ("cid1", "G0"): "1", ("dan1", "reach"): "1", ("dan1", "G0"): "1",
    }  # fmt: skip
    not_yours = html.escape(NOT_YOURS)
    for student in ("ann1", "bob1", "cid1"):
        assert f"{not_yours}: it was graded with your arm" in page(tmp_path / "out", student), student
    assert not_yours not in page(tmp_path / "out", "dan1")
    assert not any("eve" in p.name for p in (tmp_path / "out" / "feedback").iterdir())


# ------------------------------------------------------------------ the assignment lint, Chapter 2


def _chapter2_hand_ins(arm) -> dict:
    """Chapter 2 of one student's assignment (their arm), as handed in blank, answered with the teacher's code, and
    answered with typical mistakes (the sweep from the wrong pose and Ki = 1/Ti; the sweep on the course's arm and a track
    that always feeds G forward, so that its "model-free" runs are the runs with G)."""
    from tests.test_assignment import hand_ins

    pose = ("t_end=20 * hold, params=p)", "t_end=20 * hold, params=p, q0=(0.0, np.pi / 2))")
    ki = ("kp / (Ti_factor * t)", "1 / (Ti_factor * t)")
    course = [('"free", p)', '"free")'), ("t_end=20 * hold, params=p)", "t_end=20 * hold)")]
    always_g = ("JointPID(gains, gravity_compensation=gc)", "JointPID(gains, gravity_compensation=True)")
    return hand_ins("02_joint_pid", arm, {"posekis": [pose, ki], "coursearm": [*course, always_g]})


@pytest.mark.slow
def test_chapter2_lint_on_a_students_arm(tmp_path):
    """On a student's own arm: the teacher's answers get every automatic point of Chapter 2; each typical mistake costs
    its own items, with the expected and the received value on the feedback line; the blank edition gets at most 10 %,
    and every cell of it that raises uses a blank's result."""
    import nbformat
    from grading.roster import Roster
    from grading.student_arm import arm_for

    from tests.nbdeps import needed_cells
    from tests.test_assignment import _row

    names = ("blank", "teacher", "posekis", "coursearm")
    roster = tmp_path / "roster.csv"
    roster.write_text("Student,ID,SIS User ID,SIS Login ID,Section\n" + "".join(f"{n},{n},,{n},A\n" for n in names))
    secret = "lint secret"
    students = {s.ids[-1]: s for s in Roster.read(roster).students}
    hand_ins = {}
    for name in names:
        hand_ins[name] = _chapter2_hand_ins(arm_for(students[name], secret.encode()))[name]
        (tmp_path / "subs" / name).mkdir(parents=True)
        nbformat.write(hand_ins[name], tmp_path / "subs" / name / "02_joint_pid.ipynb")
    grade_with_roster(tmp_path, roster, secret, ["--timeout", "900"], timeout=3000)
    items = [i for i in engine.load_items(HIDDEN)["02_joint_pid"] if i.kind != "manual"]
    _, sheet = read_sheet(tmp_path / "out")
    got = {name: {i.id: float(sheet[name, i.id]) for i in items} for name in names}
    full = {i.id: float(i.points) for i in items}
    assert got["teacher"] == full, got["teacher"]
    with_integral = {i.id for i in items if i.function == "zn_gains" and not i.id.endswith("ZN_P")}
    assert got["posekis"] == {**full, "2.sweep": 0.0, **dict.fromkeys(with_integral, 0.0)}, got["posekis"]
    assert got["coursearm"] == {**full, "2.sweep": 0.0, "2.track": 0.0}, got["coursearm"]
    for name in ("posekis", "coursearm"):
        text = page(tmp_path / "out", name)
        for k in (k for k, v in got[name].items() if v < full[k]):
            row = _row(text, k)
            assert re.search(r"expected .* got ", row, re.S), f"{name}: {k}'s note does not say what is off: {row[-300:]}"
    assert sum(got["blank"].values()) <= 0.1 * sum(full.values()), got["blank"]
    # which cells use a blank's result: the dependencies in the answered notebook (same cells, the blanks filled in)
    blanks = {k for k, c in enumerate(hand_ins["blank"].cells) if "raise NotImplementedError(" in c.source}
    sources = ["".join(c.source) if c.cell_type == "code" else "" for c in hand_ins["teacher"].cells]
    code = [k for k, c in enumerate(hand_ins["teacher"].cells) if c.cell_type == "code"]
    raised = [int(n) for n in re.findall(r"cell (\d+) raised", page(tmp_path / "out", "blank"))]
    assert raised, "the blank edition raised nowhere"
    for n in raised:  # the grader numbers the code cells from 1, as Jupyter shows them
        k = code[n - 1]
        assert set(needed_cells(sources, [k])) & blanks, f"code cell {n} raised without using a blank: {sources[k][:200]}"
