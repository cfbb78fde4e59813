"""The shape of the package (issue 11, part 8): small modules, short functions, no private reads
across modules, no parameter a function never reads; and (issue 17, part 1) the reading order is
the import order: every import inside ``twolink`` goes strictly down :data:`FLOORS`.

The checks read the source with :mod:`ast`; nothing is imported or run. Each check is simple and
sound: it may miss a case (e.g. a private name reached through ``getattr``), but whatever it flags
is a real violation.

``KNOWN_VIOLATIONS`` lists today's violators in modules that other engineers are refactoring right
now. It may only shrink: a listed entry that no longer violates fails the test too (so the list is
kept exact), and the lead removes entries at merge time.
"""

from __future__ import annotations

import ast
import io
import sys
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "twolink"

MAX_MODULE_LINES = 700
MAX_FUNCTION_LINES = 80

# Entries: (check, "module path relative to twolink/", "qualified name or detail"). Empty: the package has no
# known violation; add one only with a comment saying why and who removes it.
KNOWN_VIOLATIONS: set[tuple[str, str, str]] = set()

#: The total reading order of ``twolink``, bottom up: floors, and within a floor the listed order. A module may
#: import only modules ranked strictly before it (at module level, inside a function or under ``TYPE_CHECKING``).
#: ``__init__`` is the package ``twolink`` itself. ``_pack`` is the private packing adapter beside ``_core`` (if present).
FLOORS: list[list[str]] = [
    ["errors", "params", "__init__", "_validate", "_core", "_pack"],
    ["gains", "kinematics", "dynamics", "trajectory", "symbolic", "_player"],
    ["conversion", "_circles", "geometry", "plotting", "stability", "sim"],
    ["control", "batch", "reference", "taskresult"],
    ["taskspace"],
    ["avoidance"],
    ["widgets", "tables", "diagrams", "exercises"],
]
#: The order inside each subpackage (its ``__init__`` last when it imports its modules, as both do).
SUBPACKAGES: dict[str, list[str]] = {
    "avoidance": [
        "_shared",
        "sensor",
        "estimate",
        "failsafe",
        "reactive",
        "strategy",
        "replan",
        "scenarios",
        "runner",
        "evaluation",
        "plots",
        "__init__",
    ],
    "exercises": ["_arms", "_compare", "_watch", "_base", "ch1", "ch2", "ch3", "ch4", "ch5", "__init__"],
}

# Not violations: a parameter that a fixed outside signature requires.
SIGNATURE_FIXED = {
    ("unused_parameter", "_core.py", "njit(kwargs)"),  # the no-numba stand-in accepts numba's keywords (cache=True, ...)
}


def modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def rel(path: Path) -> str:
    return path.relative_to(PACKAGE).as_posix()


def tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), filename=str(path))


def functions(t: ast.AST):
    """``(qualified name, node, enclosing class or None)`` for every function, methods and nested ones included."""
    out = []

    def visit(node, prefix, cls):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = f"{prefix}{child.name}"
                out.append((name, child, cls))
                visit(child, name + ".", None)
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.", child)
            else:
                visit(child, prefix, cls)

    visit(t, "", None)
    return out


def decorator_names(fn) -> set[str]:
    names = set()
    for d in fn.decorator_list:
        d = d.func if isinstance(d, ast.Call) else d
        names.add(d.attr if isinstance(d, ast.Attribute) else getattr(d, "id", ""))
    return names


def body_without_docstring(fn) -> list[ast.stmt]:
    body = fn.body
    if (
        body
        and isinstance(body[0], ast.Expr)
        and isinstance(body[0].value, ast.Constant)
        and isinstance(body[0].value.value, str)
    ):
        body = body[1:]
    return body


def is_stub(fn) -> bool:
    """A protocol stub or abstract method: only a docstring, ``...``, ``pass`` or ``raise NotImplementedError``."""
    if "abstractmethod" in decorator_names(fn):
        return True
    for stmt in body_without_docstring(fn):
        if isinstance(stmt, ast.Pass) or (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)):
            continue
        if isinstance(stmt, ast.Raise):
            exc = stmt.exc.func if isinstance(stmt.exc, ast.Call) else stmt.exc
            if getattr(exc, "id", "") == "NotImplementedError":
                continue
        return False
    return True


def is_protocol(cls) -> bool:
    return cls is not None and any(getattr(b, "id", getattr(b, "attr", "")) == "Protocol" for b in cls.bases)


# --- the four checks ----------------------------------------------------------------------------


def module_line_violations():
    for p in modules():
        if len(p.read_text().splitlines()) > MAX_MODULE_LINES:
            yield ("module_lines", rel(p), "")


def function_line_violations():
    for p in modules():
        for name, fn, _ in functions(tree(p)):
            if "njit" in decorator_names(fn):
                continue  # compiled kernels are allowed to be long
            body = body_without_docstring(fn)
            if body and body[-1].end_lineno - body[0].lineno + 1 > MAX_FUNCTION_LINES:
                yield ("function_lines", rel(p), name)


def private_names_defined(t: ast.AST) -> set[str]:
    """Private names a module defines: functions, classes, module or class assignments, ``x._name = ...`` targets."""
    names = set()
    for node in ast.walk(t):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, (ast.Store, ast.Del)):
            names.add(node.attr)
        elif isinstance(node, ast.arg):
            names.add(node.arg)
        elif isinstance(node, ast.alias):
            names.add((node.asname or node.name).split(".")[0])
    return {n for n in names if n.startswith("_") and not n.startswith("__")}


def private_read_violations():
    trees = {rel(p): tree(p) for p in modules()}
    defined = {m: private_names_defined(t) for m, t in trees.items()}
    for m, t in trees.items():
        elsewhere = set().union(*(d for k, d in defined.items() if k != m)) - defined[m]
        for node in ast.walk(t):
            # from .other import _private (the internal module twolink._core is public surface: importing it is fine)
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                src = (node.module or "").split(".")[-1]
                for a in node.names:
                    internal_module = node.module is None and (PACKAGE / f"{a.name}.py").exists()  # from . import _core
                    if a.name.startswith("_") and not a.name.startswith("__") and not internal_module:
                        yield ("private_import", m, f"{src}.{a.name}")
            # other._private where _private is defined in another module only, read through anything but self/cls
            if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Load) and node.attr in elsewhere:
                base = node.value
                if not (isinstance(base, ast.Name) and base.id in ("self", "cls")):
                    yield ("private_read", m, f"{ast.unparse(node)}")


def unused_parameter_violations():
    for p in modules():
        for name, fn, cls in functions(tree(p)):
            if is_stub(fn) or is_protocol(cls) or "overload" in decorator_names(fn):
                continue
            a = fn.args
            params = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
            params += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
            used = {n.id for n in ast.walk(fn) if isinstance(n, ast.Name)}
            for par in params:
                if par in ("self", "cls") or par.startswith("_") or par in used:
                    continue
                yield ("unused_parameter", rel(p), f"{name}({par})")


# --- the reading order is the import order -----------------------------------------------------------


def rank(dotted: str) -> tuple[int, int, int] | None:
    """Position of the module ``twolink.x`` / ``twolink.pkg.y`` in :data:`FLOORS` (``None``: not listed)."""
    parts = dotted.split(".")[1:] or ["__init__"]
    for f, floor in enumerate(FLOORS):
        if parts[0] in floor:
            i = floor.index(parts[0])
            if parts[0] not in SUBPACKAGES:
                return (f, i, 0) if len(parts) == 1 else None
            order = SUBPACKAGES[parts[0]]
            sub = parts[1] if len(parts) > 1 else "__init__"
            return (f, i, order.index(sub)) if sub in order else None
    return None


def describe(dotted: str) -> str:
    r = rank(dotted)
    if r is None:
        return f"{dotted} (not in FLOORS)"
    f, i, j = r
    name = FLOORS[f][i]
    where = f"floor {f}, {name!r} at place {i + 1} of {FLOORS[f]}"
    if name in SUBPACKAGES:
        where += f", {SUBPACKAGES[name][j]!r} at place {j + 1} of the subpackage's order {SUBPACKAGES[name]}"
    return f"{dotted} ({where})"


def module_name(path: Path) -> str:
    parts = ["twolink", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path, t: ast.AST):
    """``(imported twolink module, line, where)`` for every import in the module, wherever it is written."""
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    inside = {
        id(n): "in a function"
        for fn in ast.walk(t)
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef))
        for n in ast.walk(fn)
    }
    for node in ast.walk(t):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            inside.update({id(n): "under TYPE_CHECKING" for n in ast.walk(node)})
    for node in ast.walk(t):
        where = inside.get(id(node), "at module level")
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno, where
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for a in node.names:
                sub = f"{source}.{a.name}"
                is_module = (PACKAGE.parent / Path(*sub.split("."))).with_suffix(".py").exists() or (
                    PACKAGE.parent / Path(*sub.split(".")) / "__init__.py"
                ).exists()
                yield (sub if is_module else source), node.lineno, where


IMPORT_EXPLANATIONS: dict[tuple[str, str, str], str] = {}


def import_order_violations():
    for p in modules():
        me = module_name(p)
        mine = rank(me)
        if mine is None:
            yield ("unranked_module", rel(p), "")
            continue
        for target, line, where in imports_of(p, tree(p)):
            if target != "twolink" and not target.startswith("twolink."):
                continue
            theirs = rank(target)
            if theirs is None or theirs >= mine:
                v = ("upward_import", rel(p), target)
                way = "not in FLOORS" if theirs is None else ("sideways (itself)" if theirs == mine else "upward")
                IMPORT_EXPLANATIONS[v] = (
                    f"{rel(p)} line {line} ({where}) imports {describe(target)}, which is {way} from {describe(me)}: "
                    "a module may import only modules ranked before it"
                )
                yield v


CHECKS = {
    "module_lines": module_line_violations,
    "function_lines": function_line_violations,
    "private_reads": private_read_violations,
    "unused_parameters": unused_parameter_violations,
    "import_order": import_order_violations,
}
KINDS = {
    "module_lines": ("module_lines",),
    "function_lines": ("function_lines",),
    "private_reads": ("private_import", "private_read"),
    "unused_parameters": ("unused_parameter",),
    "import_order": ("upward_import", "unranked_module"),
}


@pytest.mark.parametrize("check", list(CHECKS))
def test_shape(check):
    found = set(CHECKS[check]()) - SIGNATURE_FIXED
    new = sorted(found - KNOWN_VIOLATIONS)
    why = "".join(f"\n  {IMPORT_EXPLANATIONS[v]}" for v in new if v in IMPORT_EXPLANATIONS)
    assert not new, (
        f"{check}: fix these (or, only for a module someone else is refactoring, list them in KNOWN_VIOLATIONS): {new}{why}"
    )
    stale = sorted(v for v in KNOWN_VIOLATIONS - found if v[0] in KINDS[check])
    assert not stale, f"{check}: these are fixed now; remove them from KNOWN_VIOLATIONS: {stale}"


def test_the_checks_can_fail(tmp_path):
    """Each check flags a small bad module (so a passing test means something)."""
    bad = tmp_path / "twolink"
    bad.mkdir()
    (bad / "a.py").write_text("class A:\n    def __init__(self):\n        self._x = 1\n")
    long_body = "\n".join(f"    y{i} = {i}" for i in range(MAX_FUNCTION_LINES + 1))
    (bad / "_core.py").write_text("")
    (bad / "b.py").write_text(
        "from . import _core\nfrom .a import _helper\n"
        "def f(obj, unused, _ok, *args, **kwargs):\n    g(*args, **kwargs)\n    return obj._x\n"
        f"def long():\n{long_body}\n" + "\n" * MAX_MODULE_LINES
    )
    global PACKAGE
    saved, PACKAGE = PACKAGE, bad
    try:
        assert set(module_line_violations()) == {("module_lines", "b.py", "")}
        assert set(function_line_violations()) == {("function_lines", "b.py", "long")}
        assert set(private_read_violations()) == {("private_import", "b.py", "a._helper"), ("private_read", "b.py", "obj._x")}
        assert set(unused_parameter_violations()) == {("unused_parameter", "b.py", "f(unused)")}
    finally:
        PACKAGE = saved


def test_the_import_order_check_can_fail(tmp_path):
    """An upward import inside a function, one under TYPE_CHECKING, a package's own __init__ and an unlisted module are caught."""
    bad = tmp_path / "twolink"
    (bad / "avoidance").mkdir(parents=True)
    (bad / "errors.py").write_text("")
    (bad / "gains.py").write_text("from . import errors\nimport twolink.params\n")  # both lower: fine
    (bad / "params.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .gains import PIDGains\n")
    (bad / "kinematics.py").write_text("def f():\n    from twolink.sim import simulate\n")
    (bad / "avoidance" / "__init__.py").write_text("from .sensor import Sensor\n")
    (bad / "avoidance" / "sensor.py").write_text("from ..geometry import Circle\nfrom . import Sensor\n")
    (bad / "geometry.py").write_text("")
    (bad / "unlisted.py").write_text("")
    global PACKAGE
    saved, PACKAGE = PACKAGE, bad
    try:
        IMPORT_EXPLANATIONS.clear()
        assert set(import_order_violations()) == {
            ("upward_import", "params.py", "twolink.gains"),
            ("upward_import", "kinematics.py", "twolink.sim"),
            ("upward_import", "avoidance/sensor.py", "twolink.avoidance"),
            ("unranked_module", "unlisted.py", ""),
        }
        why = IMPORT_EXPLANATIONS[("upward_import", "kinematics.py", "twolink.sim")]
        assert "line 2 (in a function) imports twolink.sim (floor 2" in why and "which is upward from twolink.kinematics" in why
        assert "under TYPE_CHECKING" in IMPORT_EXPLANATIONS[("upward_import", "params.py", "twolink.gains")]
    finally:
        PACKAGE = saved


# --- thin, measured (issue 17, part 6) -----------------------------------------------------------

#: Ceilings on the package's size, lines of code (:func:`code_lines`, without the :data:`CHECKER` modules) and
#: public names; they may only come down (issue 27 withdrew the goal of 4,000 lines and 150 names, and kept them).
#: Set at the size of the day (6,410 lines, 212 names), they came down to 5,655 lines and 166 names on 17 Dec, as
#: the copies, shims and internal names went. Then they rose, for new behaviour the chapters need: issue 26 added
#: the report's code's Task 5 rules (REPORT_RULES as Task5_main.m runs them, report_code_via_point,
#: BOOK_READING_RULES; 81 lines, 2 names) and the model checks that hold on any arm (stability.linear_growth and
#: its LinearGrowth, errors.BestEffortWarning; 63 lines, 3 names), merged with issue 27's helper at 5,711 lines and
#: 171 names; issue 24 added 9 lines (Chapter 5's Monte Carlo cache never fails a run, as in a student's notebook in
#: the grader's read-only root): 5,720 lines. Issue 27's cut took the package from 5,719 lines to 5,643 by removing
#: duplicated logic, not features: checks written once in _validate (whole_number, instance_of, positive_time,
#: pair_array through finite_array, the one-joint locks), one cache per arm and path for the avoidance runner and
#: scenarios, the circle fit's residuals and Jacobian computed once, imports the exercises repeated inside
#: functions, one-line wrappers and dead branches. The names came down to 162: control.tuning_table (the hidden test's
#: Ziegler-Nichols answer) and exercises.ch5.score_strategy (the 5.5 check's scorer) are private, and so are the
#: symbolic derivation's steps (dh_transform, chain_transforms, com_positions, com_jacobians, christoffel_symbols,
#: coriolis_centrifugal, potential_energy) once Chapter 1's Task 1 derives A and G by hand and no chapter calls them;
#: the 7 lines of their __all__ entries went with them (5,636). Counted like-for-like with 17 Dec, when the exercises'
#: watch (107 lines then) was inside the count, the package is still about 90 lines above that day's 5,655.
MAX_CODE_LINES = 5636
MAX_PUBLIC_NAMES = 162


def code_lines(path: Path) -> int:
    """Lines holding code: not blank, not only a comment, not part of a docstring."""
    src = path.read_text()
    docstrings = set()
    for node in ast.walk(ast.parse(src)):
        body = getattr(node, "body", None)
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and body:
            first = body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                docstrings.update(range(first.lineno, first.end_lineno + 1))
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER}
    lines = set()
    for tok in tokenize.generate_tokens(io.StringIO(src).readline):
        if tok.type not in skip:
            lines.update(range(tok.start[0], tok.end[0] + 1))
    return len(lines - docstrings)


def public_names() -> dict[str, list[str]]:
    """``{module path: public names}``: top-level functions, classes and constants of each public module."""
    out = {}
    for p in modules():
        if p.stem.startswith("_") and p.stem != "__init__":
            continue  # a private module's names are private
        names = []
        for node in tree(p).body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.append(node.name)
            elif isinstance(node, ast.Assign):
                names += [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                names.append(node.target.id)
        out[rel(p)] = [n for n in names if not n.startswith("_")]
    return out


#: The checker's machinery that the grader's sandboxed child imports from the package (issue 24: one watcher, one
#: comparison, one table of arms for the exercises and the grader; before, the grader had its own copies in
#: ``tools/grading`` and ``instructor/hidden``). Not the helper a reader studies, so not in its size.
CHECKER = {"exercises/_watch.py", "exercises/_compare.py", "exercises/_arms.py"}


def test_thin():
    """The package's size, counted without docstrings, comments and blank lines, stays at or below its ceiling."""
    total = sum(code_lines(p) for p in modules() if rel(p) not in CHECKER)
    n_names = sum(len(v) for v in public_names().values())
    assert total <= MAX_CODE_LINES, f"twolink/ has {total} lines of code, more than {MAX_CODE_LINES}"
    assert n_names <= MAX_PUBLIC_NAMES, f"twolink/ has {n_names} public names, more than {MAX_PUBLIC_NAMES}"


def _chapter_code() -> str:
    """The code a reader runs: the code cells of the chapters and book pages and the code blocks of the book's pages."""
    import json
    import re

    cells = [
        "".join(c["source"])
        for p in [*ROOT.glob("notebooks/*.ipynb"), *ROOT.glob("book/*.ipynb")]
        for c in json.loads(p.read_text())["cells"]
        if c["cell_type"] == "code"
    ]
    blocks = [b for p in ROOT.glob("book/*.md") for b in re.findall(r"```[^\n]*\n(.*?)```", p.read_text(), re.S)]
    return "\n".join(cells + [b for b in blocks if "automodule" not in b])


def _api_lines() -> list[str]:
    """The API page's one-line entries: ``- {role}`twolink.module.Name`: why a reader would use it``."""
    return [line for p in ROOT.glob("book/api*.md") for line in p.read_text().splitlines() if line.startswith("- {")]


def idle_public_names() -> list[str]:
    """Public names that no chapter's code, exercise or instructor-side file uses and no API entry explains."""
    import re

    used = _chapter_code() + "\n".join(
        p.read_text()
        for p in [*(ROOT / "instructor").rglob("*.py"), *(PACKAGE / "exercises").glob("*.py"), *(ROOT / "tools").rglob("*.py")]
    )
    entries = {}
    for line in _api_lines():
        m = re.match(r"- \{\w+\}`twolink\.[\w.]*?(\w+)`: (.*)", line)
        if m and len(m.group(2).split()) >= 6:  # the line says why a reader would use it
            entries[m.group(1)] = m.group(2)
    idle = []
    for module, names in public_names().items():
        idle += [f"{module}:{n}" for n in names if n not in entries and not re.search(rf"\b{re.escape(n)}\b", used)]
    return idle


def test_every_public_name_serves():
    """A public name is used by a chapter's or book page's code, an exercise or the instructor's side, or has an entry
    on the API page (an extension point, options class, result type or error, with one line saying why a reader would
    use it); anything else is private or goes. Use inside the package alone does not count."""
    idle = idle_public_names()
    assert not idle, f"public names that serve no chapter, exercise, instructor or API entry: {idle}"


def private_imports(code: str) -> list[str]:
    """The statements of ``code`` that reach a private module or name of twolink (``_core``, ``twolink._validate``, ...)."""
    import re

    pattern = r"^\s*(?:from\s+twolink[\w.]*\s+import\s+\(?[^\n]*\b_\w+|from\s+twolink(?:\.\w+)*\._\w+|import\s+twolink(?:\.\w+)*\._\w+).*"
    return [m.group(0).strip() for m in re.finditer(pattern, code, re.M)] + re.findall(r"\btwolink\._\w+", code)


def test_no_chapter_imports_a_private_module():
    """Each chapter imports what it teaches: what a reader runs names public modules only (issue 27, part 4)."""
    assert private_imports(_chapter_code()) == []
    bad = "from twolink import _core, plotting\nfrom twolink.avoidance._shared import CASES\nimport twolink._validate\n"
    assert len(private_imports(bad)) == 4  # three statements, and twolink._validate by name


#: A chapter's imports of twolink fit in a few lines: one cell near the top holds them all, in at most this many
#: statements (issue 27, part 4). Before, Chapters 2 to 5 and the reproduction page had 12, 19, 15, 17 and 20, spread
#: over up to 8 cells; a name a chapter uses once is reached through its module (``stability.linear_growth``).
MAX_IMPORT_STATEMENTS = 9


def twolink_imports(nb: Path) -> dict[int, int]:
    """``{code cell number: import statements of twolink}`` of a notebook (cells that import none left out)."""
    import json

    out = {}
    code = [c for c in json.loads(nb.read_text())["cells"] if c["cell_type"] == "code"]
    for i, cell in enumerate(code):
        src = "\n".join(line for line in "".join(cell["source"]).splitlines() if not line.lstrip().startswith(("%", "!")))
        n = sum(
            isinstance(s, ast.ImportFrom)
            and (s.module or "").split(".")[0] == "twolink"
            or isinstance(s, ast.Import)
            and any(a.name.split(".")[0] == "twolink" for a in s.names)
            for s in ast.walk(ast.parse(src))
        )
        if n:
            out[i] = n
    return out


@pytest.mark.parametrize(
    "nb", [*sorted(ROOT.glob("notebooks/*.ipynb")), *sorted(ROOT.glob("book/*.ipynb"))], ids=lambda p: p.stem
)
def test_each_chapter_imports_in_a_few_lines(nb):
    """Every chapter and book page imports twolink in one cell, in at most MAX_IMPORT_STATEMENTS statements."""
    found = twolink_imports(nb)
    assert len(found) == 1, f"{nb.name}: twolink is imported in code cells {sorted(found)}; import it in one cell"
    (n,) = found.values()
    assert n <= MAX_IMPORT_STATEMENTS, f"{nb.name}: {n} import statements of twolink, more than {MAX_IMPORT_STATEMENTS}"


def test_the_import_count_sees_every_form(tmp_path):
    import json

    src = [
        "%pip install x\nfrom twolink import plotting\nimport twolink.kinematics as k\n",
        "def f():\n    from twolink.sim import simulate\n",
    ]
    nb = tmp_path / "x.ipynb"
    nb.write_text(json.dumps({"cells": [{"cell_type": "code", "source": s} for s in src]}))
    assert twolink_imports(nb) == {0: 2, 1: 1}


def test_the_reach_check_sees_an_unexplained_name(monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "_api_lines", lambda: ["- {class}`twolink.batch.StepMetrics`: a result."])
    assert "batch.py:StepMetrics" in idle_public_names()  # an entry of fewer than six words explains nothing
    monkeypatch.setattr(sys.modules[__name__], "_api_lines", lambda: [])
    assert "gains.py:JointController" in idle_public_names()  # used only inside the package and in prose


def test_code_lines_counts_code_only(tmp_path):
    src = tmp_path / "m.py"
    src.write_text('"""Doc\nstring."""\n\n# comment\nx = (\n    1,\n)\n\n\ndef f():\n    """Doc."""\n    return x  # trailing\n')
    assert code_lines(src) == 5


def kernel_call_violations(root: Path = PACKAGE):
    """Every way a module reaches a kernel of ``_core.KERNELS`` other than calling ``_core.name(...)``.

    Yields ``(kind, module, detail)``: ``undeclared_kernel`` (a compiled function of ``_core`` missing from the
    list, or a listed name that is none), ``kernel_import`` (``from ._core import name``), ``kernel_alias`` (a
    kernel named without being called: bound to another name, stored, passed).
    """
    core = tree(root / "_core.py")
    compiled = {
        f.name
        for f in core.body
        if isinstance(f, ast.FunctionDef)
        and any(
            isinstance(d, ast.Call) and getattr(d.func, "id", "") == "njit" or getattr(d, "id", "") == "njit"
            for d in f.decorator_list
        )
    }
    listed = next(
        (
            ast.literal_eval(n.value)
            for n in core.body
            if isinstance(n, ast.AnnAssign) and getattr(n.target, "id", "") == "KERNELS"
        ),
        {},
    )
    for name in sorted(compiled ^ set(listed)):
        yield ("undeclared_kernel", "_core.py", name)
    for p in sorted(q for q in root.rglob("*.py") if "__pycache__" not in q.parts and q.name != "_core.py"):
        t, where = ast.parse(p.read_text()), p.relative_to(root).as_posix()
        called = {id(n.func) for n in ast.walk(t) if isinstance(n, ast.Call)}
        for n in ast.walk(t):
            if isinstance(n, ast.ImportFrom) and (n.module or "").split(".")[-1] == "_core":
                for a in n.names:
                    if a.name in listed:
                        yield ("kernel_import", where, a.name)
            elif isinstance(n, ast.Attribute) and getattr(n.value, "id", "") == "_core" and n.attr in listed:
                if id(n) not in called:
                    yield ("kernel_alias", where, n.attr)


def test_every_module_calls_the_kernels_through_core():
    """The kernels a checker may swap or watch are listed once, beside them (``_core.KERNELS``), and every module
    calls each as ``_core.name(...)``: no ``from ._core import name``, no kernel bound to a name of its own."""
    assert not sorted(kernel_call_violations())


def test_the_kernel_rule_can_fail(tmp_path):
    pkg = tmp_path / "twolink"
    pkg.mkdir()
    (pkg / "_core.py").write_text(
        "@njit(cache=True)\ndef fast(x):\n    return x\n\n@njit\ndef hidden(x):\n    return x\n\nKERNELS: dict = {'fast': ()}\n"
    )
    (pkg / "user.py").write_text(
        "from . import _core\nfrom ._core import fast\n\nf = _core.fast\n\ndef g(x):\n    return _core.fast(x)\n"
    )
    assert sorted(kernel_call_violations(pkg)) == [
        ("kernel_alias", "user.py", "fast"),
        ("kernel_import", "user.py", "fast"),
        ("undeclared_kernel", "_core.py", "hidden"),
    ]


def test_exercises_name_what_they_forbid_by_object():
    """A code exercise's forbidden and allowed functions are objects (callables that give them), never strings."""
    from twolink.exercises._base import _REGISTRY, register

    for ex in _REGISTRY.values():
        for field in (ex.forbidden, ex.allowed):
            if field is not None:
                objs = tuple(field())
                assert objs and all(callable(o) and not isinstance(o, str) for o in objs), (ex.id, objs)
    with pytest.raises(ValueError, match="callable giving package objects"):
        register("9.9", "t", "a", lambda: None, cases=lambda rng: (), forbidden=("_core.fk_jac",))
