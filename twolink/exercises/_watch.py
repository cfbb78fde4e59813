"""Does a reader's function call the package function the exercise asks them to write?

Two looks, because compiled kernels (numba dispatchers) do not show up in a profiler:

* before the function runs, the names it uses (its globals, closures, defaults, and attributes of
  the modules it names, following helper functions the reader wrote) are looked up;
* while it runs, :class:`Watch` (``sys.setprofile``) records every call of a forbidden
  function's code object, whoever makes the call; a forbidden compiled kernel is replaced, for
  that time, by a Python stand-in in its module (the package calls its kernels as ``_core.name``),
  which records the call and runs the kernel.
"""

from __future__ import annotations

import inspect
import sys
import types

__all__ = ["forbidden_table", "forbidden_name", "names_used", "Watch"]


def _name(f) -> str:
    f = getattr(f, "py_func", f)
    mod = getattr(f, "__module__", None) or "?"
    return f"{mod}.{getattr(f, '__qualname__', getattr(f, '__name__', repr(f)))}"


def forbidden_table(funcs) -> dict:
    """``{"ids": {id(obj): name}, "codes": {code: name}}`` of the functions (and their compiled forms)."""
    ids, codes, kernels = {}, {}, []
    for f in funcs:
        name = _name(f)
        module = sys.modules.get(getattr(getattr(f, "py_func", None), "__module__", None) or "")
        if module is not None and getattr(module, f.__name__, None) is f:
            kernels.append((module, f.__name__, f, name))
        for obj in (f, getattr(f, "py_func", None), getattr(f, "__func__", None), getattr(f, "__wrapped__", None)):
            if obj is None:
                continue
            ids[id(obj)] = name
            code = getattr(obj, "__code__", None)
            if code is not None:
                codes[code] = name
    return {"ids": ids, "codes": codes, "kernels": kernels, "keep": list(funcs)}  # keep: the ids stay valid


def forbidden_name(obj, table: dict) -> str | None:
    """The name of ``obj`` if it is one of the forbidden functions."""
    return table["ids"].get(id(obj)) or table["codes"].get(getattr(obj, "__code__", None))


def _codes(code: types.CodeType):
    yield code
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            yield from _codes(c)


def _own(f) -> bool:
    """A function or class the reader wrote (not the package's, not a library's)."""
    mod = getattr(f, "__module__", "") or ""
    return not (mod.startswith("twolink") or mod.startswith("numpy") or mod.startswith("scipy"))


def _referenced(fn) -> list:
    """Functions to scan for ``fn``: itself, or the methods of a class or instance the reader wrote."""
    if isinstance(fn, (types.FunctionType, types.MethodType)):
        return [getattr(fn, "__func__", fn)]
    cls = fn if isinstance(fn, type) else type(fn)
    attrs = (inspect.getattr_static(cls, k, None) for k in dir(cls)) if _own(cls) else ()
    return [f for a in attrs if isinstance(f := getattr(a, "__func__", a), types.FunctionType)]


def names_used(fn, table: dict, _seen=None) -> str | None:
    """The name of a forbidden function that ``fn`` (or a helper of the reader's it uses) refers to, if any."""
    seen = set() if _seen is None else _seen
    for f in _referenced(fn):
        if id(f) in seen:
            continue
        seen.add(id(f))
        names = {n for c in _codes(f.__code__) for n in c.co_names}
        values = [f.__globals__.get(n) for n in names]
        values += [c.cell_contents for c in (f.__closure__ or ()) if _filled(c)]
        values += list(f.__defaults__ or ()) + list((f.__kwdefaults__ or {}).values())
        for v in values:
            hit = _hit(v, names, table)
            if hit:
                return hit
            if callable(v) and _own(v) and not isinstance(v, type(sys)):
                hit = names_used(v, table, seen)
                if hit:
                    return hit
    return None


def _filled(cell) -> bool:
    try:
        cell.cell_contents  # noqa: B018
    except ValueError:
        return False
    return True


def _hit(v, names: set, table: dict, depth: int = 0) -> str | None:
    hit = forbidden_name(v, table)
    if hit or depth > 2:
        return hit
    if isinstance(v, types.ModuleType) or (isinstance(v, type) and not _own(v)):
        for n in names:
            a = getattr(v, n, None)
            if a is not None and a is not v:
                hit = _hit(a, names, table, depth + 1)
                if hit:
                    return hit
    return None


class Watch:
    """Records (``.hit``) the first call of a forbidden function while active (a context manager)."""

    def __init__(self, table: dict, allowed: dict | None = None):
        self.codes, self.ids, self.kernels, self.hit = table["codes"], table["ids"], table["kernels"], None
        self.allowed, self.inside = (allowed or {"codes": {}})["codes"], 0  # calls made by an allowed helper are its own

    def _profile(self, frame, event, arg):
        if frame.f_code in self.allowed:
            self.inside += {"call": 1, "return": -1}.get(event, 0)
            return
        if self.hit is None and self.inside == 0:
            if event == "call":
                self.hit = self.codes.get(frame.f_code)
            elif event == "c_call":
                self.hit = self.ids.get(id(arg))

    def _stand_in(self, kernel, name: str):
        def stand_in(*args, **kwargs):
            if self.hit is None and self.inside == 0:
                self.hit = name
            return kernel(*args, **kwargs)

        return stand_in

    def __enter__(self):
        for module, attr, kernel, name in self.kernels:
            setattr(module, attr, self._stand_in(kernel, name))
        self._old = sys.getprofile()
        sys.setprofile(self._profile)
        return self

    def __exit__(self, *_exc):
        sys.setprofile(self._old)
        for module, attr, kernel, _name in self.kernels:
            setattr(module, attr, kernel)
        return False
