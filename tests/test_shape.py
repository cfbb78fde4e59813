"""The shape of the package (issue 11, part 8): small modules, short functions, no private reads
across modules, no parameter a function never reads.

The checks read the source with :mod:`ast`; nothing is imported or run. Each check is simple and
sound: it may miss a case (e.g. a private name reached through ``getattr``), but whatever it flags
is a real violation.

``KNOWN_VIOLATIONS`` lists today's violators in modules that other engineers are refactoring right
now. It may only shrink: a listed entry that no longer violates fails the test too (so the list is
kept exact), and the lead removes entries at merge time.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "twolink"

MAX_MODULE_LINES = 700
MAX_FUNCTION_LINES = 80

# Entries: (check, "module path relative to twolink/", "qualified name or detail").
# Modules being refactored in parallel (obstacle -> twolink/avoidance/, control, batch, plotting, widgets,
# symbolic, exercises) keep their current violations here until that work lands; shrink it at merge time.
KNOWN_VIOLATIONS: set[tuple[str, str, str]] = {
    # obstacle.py: 1351 lines and the 215-line run_avoidance loop; being replaced by twolink/avoidance/
    ("module_lines", "obstacle.py", ""),
    ("function_lines", "obstacle.py", "run_avoidance"),
    # obstacle.py reads the old private conversion names (twolink.taskspace keeps aliases until it moves)
    ("private_import", "obstacle.py", "taskspace._convert"),
    ("private_import", "obstacle.py", "taskspace._damping_mode"),
    # obstacle.py: `consistency=` is documented but never read (issue 11)
    ("unused_parameter", "obstacle.py", "run_avoidance(consistency)"),
    # control.py: 706 lines after the stability work (its re-exports of twolink.stability); owner: stab
    ("module_lines", "control.py", ""),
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


CHECKS = {
    "module_lines": module_line_violations,
    "function_lines": function_line_violations,
    "private_reads": private_read_violations,
    "unused_parameters": unused_parameter_violations,
}
KINDS = {
    "module_lines": ("module_lines",),
    "function_lines": ("function_lines",),
    "private_reads": ("private_import", "private_read"),
    "unused_parameters": ("unused_parameter",),
}


@pytest.mark.parametrize("check", list(CHECKS))
def test_shape(check):
    found = set(CHECKS[check]()) - SIGNATURE_FIXED
    new = sorted(found - KNOWN_VIOLATIONS)
    assert not new, (
        f"{check}: fix these (or, only for a module someone else is refactoring, list them in KNOWN_VIOLATIONS): {new}"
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
