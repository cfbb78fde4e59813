"""Which cells of a notebook a given cell depends on, found with ``ast`` (names defined, used, changed).

Used by the tests that need only part of a chapter: the student edition (its exercise cells) and
the JupyterLab tests (the slider's cell). Over-includes rather than misses: a method call
``x.f(...)`` counts as a change of ``x``, a star import or a cell that does not parse as a
definition of everything.
"""

from __future__ import annotations

import ast
import threading
from functools import lru_cache


def _code(source: str) -> str:
    """Cell source as plain Python (IPython magics and shell escapes dropped)."""
    return "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines())


_PARSE_LOCK = threading.Lock()


@lru_cache(maxsize=4096)
def _parse(source: str) -> ast.Module:
    """``ast.parse`` of a cell, one thread at a time (SyntaxError propagates).

    CPython 3.11's ast.parse keeps its recursion count in state shared by all threads: two
    threads parsing at once can raise "SystemError: AST constructor recursion depth mismatch"
    (it did here, in the student-edition test, which prunes two chapters at once; cf. gh-106905).
    """
    with _PARSE_LOCK:
        return ast.parse(_code(source))


_SCOPES = (
    ast.FunctionDef,
    ast.AsyncFunctionDef,
    ast.Lambda,
    ast.ClassDef,
    ast.ListComp,
    ast.SetComp,
    ast.DictComp,
    ast.GeneratorExp,
)


def _bound_inside(node: ast.AST) -> set[str]:
    """Names local to a function, lambda, class body or comprehension (its parameters and everything it binds)."""
    names: set[str] = set()
    if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
        a = node.args
        names |= {x.arg for x in [*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg, a.kwarg] if x is not None}
    declared_global: set[str] = set()
    for sub in ast.walk(node):
        if sub is node:
            continue
        if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Store | ast.Del):
            names.add(sub.id)
        elif isinstance(sub, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(sub.name)
        elif isinstance(sub, ast.Import | ast.ImportFrom):
            names |= {(al.asname or al.name).split(".")[0] for al in sub.names}
        elif isinstance(sub, ast.Global):
            declared_global |= set(sub.names)
    return names - declared_global


def names_of(source: str) -> tuple[set[str], set[str], set[str]]:
    """(defined, used, changed-in-place) module-level names of a cell; ``"*"`` in defined for a star import.

    Names local to a function, class body or comprehension neither define nor count as used.
    """
    try:
        tree = _parse(source)
    except SyntaxError:
        return {"*"}, set(), set()
    defined, used, changed = set(), set(), set()

    def visit(node: ast.AST, local: frozenset[str]) -> None:
        if isinstance(node, _SCOPES):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                (defined if not local else set()).add(node.name)
                outer = [*node.decorator_list]
                if isinstance(node, ast.ClassDef):
                    outer += [*node.bases, *node.keywords]
                else:
                    outer += [*node.args.defaults, *[d for d in node.args.kw_defaults if d is not None]]
                for child in outer:  # evaluated where the definition stands
                    visit(child, local)
                inner = [*node.body]
            elif isinstance(node, ast.Lambda):
                inner = [node.body]
            else:
                inner = list(ast.iter_child_nodes(node))
            scope = local | _bound_inside(node)
            for child in inner:
                visit(child, scope)
            return
        if isinstance(node, ast.Name):
            if isinstance(node.ctx, ast.Store | ast.Del):
                if not local:
                    defined.add(node.id)
            elif node.id not in local:
                used.add(node.id)
        elif isinstance(node, ast.Import | ast.ImportFrom) and not local:
            for alias in node.names:
                defined.add("*" if alias.name == "*" else (alias.asname or alias.name).split(".")[0])
        elif isinstance(node, ast.Attribute | ast.Subscript) and isinstance(node.ctx, ast.Store):
            base = node.value
            while isinstance(base, ast.Attribute | ast.Subscript):
                base = base.value
            if isinstance(base, ast.Name) and base.id not in local:
                changed.add(base.id)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and isinstance(node.func.value, ast.Name):
            if node.func.value.id not in local:
                changed.add(node.func.value.id)  # x.append(...), x.update(...): may change x
        for child in ast.iter_child_nodes(node):
            visit(child, local)

    visit(tree, frozenset())
    return defined, used, changed


def needed_cells(sources: list[str], targets: list[int]) -> list[int]:
    """Indices of the cells the ``targets`` depend on (and the targets), in order."""
    needed: set[str] = set()
    keep = set(targets)
    modules = set()  # np.sin(...) does not change np
    for src in sources:
        try:
            modules |= {
                (a.asname or a.name).split(".")[0] for n in ast.walk(_parse(src)) if isinstance(n, ast.Import) for a in n.names
            }
            modules |= {a.asname or a.name for n in ast.walk(_parse(src)) if isinstance(n, ast.ImportFrom) for a in n.names}
        except SyntaxError:
            pass
    for i in reversed(range(len(sources))):
        defined, used, changed = names_of(sources[i])
        changed -= modules
        if i in keep or "*" in defined or (defined | changed) & needed:
            keep.add(i)
            needed |= used
    return sorted(keep)
