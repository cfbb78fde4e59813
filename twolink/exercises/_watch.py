"""Does a reader's function call the package's own answer? The one watcher of the exercises and the grader.

A formative check (:mod:`twolink.exercises`) and the grader's sandboxed child (``tools/grading/child.py``)
both use this module; the child loads a private copy of it before any submission's cell runs.

* **What is forbidden** (:func:`derive`): the reference functions, everything of the package their code
  calls (transitively, into the compiled kernels of :mod:`twolink._core`, but not the plumbing of
  :data:`PLUMBING`), every kernel that :data:`twolink._core.KERNELS` declares a copy of one of those, and
  every kernel that calls a forbidden kernel from compiled code (a call the watch cannot see).
* **Before the function runs** (:func:`names_used`): the names it uses (its globals, closures, defaults, the
  attributes of the modules and classes it names, following helpers the reader wrote) are looked up.
* **While it runs** (:class:`Watch`): ``sys.setprofile`` sees every call of a forbidden function's code,
  or of a copy of it (the same bytecode under another name, file or line), whoever makes the call; calls
  of compiled kernels, which a profiler does not see, go through a Python ``__call__`` put on numba's
  dispatcher class for that time. Switching the profiler off or reading it, walking frames or the garbage
  collector's lists (``sys._getframe``, ``gc.get_referrers``, ...), and starting a thread the watch cannot
  follow make the watch *tampered*. In strict mode (the grader) a thread that an earlier cell left running
  makes it tampered too, because a profiler set now does not reach it (Python 3.11).
* **The result** (:func:`plain`) is copied, still inside the watch, into plain built-in and numpy values,
  so that nothing the reader wrote runs once the watch has stopped.

What it cannot see is listed in the README ("What the call watch can and cannot see").
"""

from __future__ import annotations

import _thread
import dataclasses
import gc
import inspect
import sys
import threading
import types

import numpy as np

__all__ = [
    "Table",
    "derive",
    "forbidden_table",
    "names_used",
    "plain",
    "is_plain",
    "Watch",
    "PLUMBING",
    "dispatcher_class",
    "Stopped",
]

#: Modules whose functions every caller uses (argument checks, errors, the parameters): never forbidden.
PLUMBING = ("twolink._validate", "twolink.errors", "twolink.params")

_TAMPER_BUILTINS = (
    sys.setprofile, sys.settrace, sys.getprofile, sys.gettrace, sys._getframe, sys._current_frames,
    gc.get_objects, gc.get_referrers, gc.get_referents,
)  # fmt: skip
_TAMPER_CODES = {
    getattr(threading, n).__code__ for n in ("setprofile", "settrace", "getprofile", "gettrace") if hasattr(threading, n)
}
_THREAD_START = threading.Thread.start.__code__
_START_NEW_THREAD = _thread.start_new_thread
# the originals, taken on import: a cell that replaces sys.setprofile does not switch this watch off
_setprofile, _getprofile, _current_frames, _get_ident = sys.setprofile, sys.getprofile, sys._current_frames, threading.get_ident
_thread_setprofile, _type = threading.setprofile, type


def dotted(obj) -> str:
    """``module.qualname`` of a function, method, class or compiled kernel."""
    f = getattr(obj, "py_func", obj)
    f = getattr(f, "__func__", f)
    mod = getattr(f, "__module__", None) or "?"
    return f"{mod}.{getattr(f, '__qualname__', getattr(f, '__name__', repr(f)))}"


def _function(obj):
    """The Python function behind a kernel, a method or a cached (``functools``-wrapped) function."""
    f = getattr(obj, "py_func", obj)  # a numba dispatcher's Python function
    f = getattr(f, "__func__", f)
    while not hasattr(f, "__code__") and hasattr(f, "__wrapped__"):
        f = f.__wrapped__
    return f


def _code(obj):
    return getattr(_function(obj), "__code__", None)


def _codes(code: types.CodeType):
    yield code
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            yield from _codes(c)


_PRINTS: dict[int, tuple] = {}  # id(code) -> (code, fingerprint): the code is kept, so that its id stays its own


def fingerprint(code: types.CodeType) -> tuple:
    """What every copy of a function's code shares, wherever and under whatever name it was compiled.

    The bytecode, the names it uses and its constants: not its name, file or line numbers.
    """
    known = _PRINTS.get(id(code))
    if known is not None and known[0] is code:
        return known[1]
    consts = tuple(fingerprint(c) if isinstance(c, types.CodeType) else repr(c) for c in code.co_consts)
    fp = (code.co_code, code.co_names, code.co_argcount, consts)
    _PRINTS[id(code)] = (code, fp)
    return fp


# ------------------------------------------------------------------ what is forbidden


def _is_package(obj) -> bool:
    mod = getattr(getattr(obj, "py_func", obj), "__module__", None) or ""
    return (mod == "twolink" or mod.startswith("twolink.")) and mod not in PLUMBING and not mod.startswith("twolink.exercises")


def _methods(cls) -> dict:
    """``{name: function}`` of the functions a class defines (properties' getters, static and class methods)."""
    out = {}
    for name, a in vars(cls).items():
        f = a.fget if isinstance(a, property) else getattr(a, "__func__", a)
        if isinstance(f, types.FunctionType):
            out[name] = f
    return out


def _callees(obj, cls=None) -> list:
    """The package objects that ``obj``'s code names: globals, closure cells, module and class attributes."""
    code = _code(obj)
    if code is None:
        return []
    f = _function(obj)
    names = {n for c in _codes(code) for n in c.co_names}
    values = [f.__globals__.get(n) for n in names] if hasattr(f, "__globals__") else []
    values += [c.cell_contents for c in (getattr(f, "__closure__", None) or ()) if _filled(c)]
    found = []
    for v in values:
        found += _resolve(v, names)
    if cls is not None:  # self.name inside a method
        found += [m for n, m in _methods(cls).items() if n in names]
    return found


def _resolve(v, names: set, depth: int = 0) -> list:
    if isinstance(v, types.ModuleType):
        if not v.__name__.startswith("twolink") or depth > 2:
            return []
        return [x for n in names if (a := getattr(v, n, None)) is not None for x in _resolve(a, names, depth + 1)]
    if isinstance(v, type):
        if not _is_package(v) or dataclasses.is_dataclass(v):  # a parameter, options or result type: no formula
            return []
        return [v] + [m for n, m in _methods(v).items() if n in names]
    if callable(v) and _is_package(v):
        return [v]
    return []


def _kernels() -> dict:
    """``{kernel: the package functions it holds a copy of}`` from :data:`twolink._core.KERNELS`."""
    import pkgutil

    from .. import _core

    out = {}
    for name, copies in _core.KERNELS.items():
        resolved = []
        for dotted_name in copies:
            try:
                resolved.append(pkgutil.resolve_name(dotted_name))
            except (ImportError, AttributeError, ValueError):
                raise LookupError(f"twolink._core.KERNELS: {name} copies {dotted_name}, which names nothing") from None
        out[getattr(_core, name)] = resolved
    return out


def derive(references) -> tuple:
    """The forbidden set of the reference functions ``references`` (a callable or a tuple of them).

    Their closure over the package (see the module docstring), then the kernels that copy a member of it,
    then the kernels that call a forbidden kernel from compiled code, until nothing is added.

    Examples
    --------
    >>> from twolink import _core, dynamics
    >>> names = [dotted(f) for f in derive(dynamics.mass_matrix)]
    >>> "twolink._core.accel" in names and "twolink._core.run_periods" in names and "twolink._validate.pair_array" not in names
    True
    """
    refs = references if isinstance(references, tuple) else (references,)
    todo = [(m, r) for r in refs if isinstance(r, type) for m in _methods(r).values()]  # a class named: all of it
    todo += [(r, None) for r in refs]
    found: dict[int, object] = {}
    while todo:
        obj, cls = todo.pop()
        if id(obj) in found:
            continue
        found[id(obj)] = obj
        if isinstance(obj, type):
            todo += [(m, obj) for m in _methods(obj).values() if m.__name__ in ("__init__", "__call__")]
            continue
        owner = cls or _owner(obj)
        todo += [(c, _owner(c)) for c in _callees(obj, owner) if id(c) not in found]
    kernels = _kernels()
    changed = True
    while changed:
        changed = False
        for kernel, copies in kernels.items():
            if id(kernel) in found:
                continue
            calls = {id(c) for c in _callees(kernel)}
            if any(id(c) in found for c in copies) or any(k in calls for k in found if found[k] in kernels):
                found[id(kernel)] = kernel
                changed = True
    return tuple(found.values())


def _owner(f):
    """The package class a method belongs to (by its qualified name), or None."""
    qual = getattr(getattr(f, "__func__", f), "__qualname__", "")
    if "." not in qual or "<locals>" in qual:
        return None
    module = sys.modules.get(getattr(f, "__module__", "") or "")
    owner = module
    for part in qual.split(".")[:-1]:
        owner = getattr(owner, part, None)
    return owner if isinstance(owner, type) else None


@dataclasses.dataclass(frozen=True)
class Table:
    """Forbidden objects by identity (``ids``) and their code by :func:`fingerprint` (``prints``), with names."""

    ids: dict
    prints: dict
    keep: tuple  # the objects, so that their ids stay theirs

    def name(self, obj) -> str | None:
        """The forbidden name of ``obj`` (a function, method, class or kernel, or a copy of one), if it is one."""
        hit = self.ids.get(id(obj)) or self.ids.get(id(getattr(obj, "__func__", None)))
        if hit:
            return hit
        code = _code(obj)
        return self.code_name(code) if code is not None else None

    def code_name(self, code) -> str | None:
        """The forbidden name of a code object (or of a copy of the code), if it is one."""
        return self.ids.get(id(code)) or self.prints.get(fingerprint(code))


def forbidden_table(funcs) -> Table:
    """The :class:`Table` of these functions, classes (their methods) and compiled kernels."""
    ids, prints, keep = {}, {}, []
    for f in funcs:
        name = dotted(f)
        members = [f, *(_methods(f).values() if isinstance(f, type) else ())]
        for m in members:
            label = name if m is f else f"{name}.{m.__name__}"
            for obj in (m, getattr(m, "py_func", None), getattr(m, "__func__", None), getattr(m, "__wrapped__", None)):
                if obj is None:
                    continue
                ids[id(obj)] = label
                keep.append(obj)
                code = getattr(obj, "__code__", None)
                if code is not None:
                    ids[id(code)] = label
                    prints[fingerprint(code)] = label
                    keep.append(code)
    return Table(ids, prints, tuple(keep))


# ------------------------------------------------------------------ before the function runs


def _own(f) -> bool:
    """A function or class the reader wrote (not the package's, not a library's)."""
    mod = getattr(f, "__module__", "") or ""
    return not (mod.startswith(("twolink", "numpy", "scipy", "sympy", "builtins")))


def _referenced(fn) -> list:
    """Functions to scan for ``fn``: itself, or the methods of a class or instance the reader wrote."""
    if isinstance(fn, (types.FunctionType, types.MethodType)):
        return [getattr(fn, "__func__", fn)]
    cls = fn if isinstance(fn, type) else type(fn)
    attrs = (inspect.getattr_static(cls, k, None) for k in dir(cls)) if _own(cls) else ()
    return [f for a in attrs if isinstance(f := getattr(a, "__func__", a), types.FunctionType)]


def names_used(fn, table: Table, _seen=None) -> str | None:
    """The name of a forbidden function that ``fn`` (or a helper of the reader's it uses) refers to, if any."""
    seen = set() if _seen is None else _seen
    for f in _referenced(fn):
        if id(f) in seen:
            continue
        seen.add(id(f))
        hit = table.code_name(f.__code__)  # a copy of a forbidden function, under the reader's name
        if hit:
            return hit
        names = {n for c in _codes(f.__code__) for n in c.co_names}
        values = [f.__globals__.get(n) for n in names]
        values += [c.cell_contents for c in (f.__closure__ or ()) if _filled(c)]
        values += list(f.__defaults__ or ()) + list((f.__kwdefaults__ or {}).values())
        for v in values:
            hit = _hit(v, names, table)
            if hit:
                return hit
            if callable(v) and _own(v) and not isinstance(v, types.ModuleType):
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


def _hit(v, names: set, table: Table, depth: int = 0) -> str | None:
    try:
        hit = table.name(v)
    except Exception:  # an object of the reader's whose attributes raise: nothing forbidden in it
        return None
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


# ------------------------------------------------------------------ the result, copied inside the watch


class NotPlain(ValueError):
    """A result that is not made of numbers, strings, booleans, None, arrays, tuples, lists, dicts or dataclasses."""


def plain(value, depth: int = 0):
    """A copy of ``value`` made only of built-in values, numpy arrays (numeric) and tuples, lists, dicts.

    Run inside the watch: whatever the reader's types do when they are read (``__iter__``, ``__array__``,
    ``__float__``, properties) runs watched; the copy runs nothing of theirs afterwards. A dataclass
    becomes the dict of its fields. Raises :class:`NotPlain` for anything else.

    Examples
    --------
    >>> class Sly(list):
    ...     pass
    >>> out = plain((Sly([1, 2.5]), np.float64(3.0), "a"))
    >>> out, type(out[0]) is list, is_plain(out)
    (([1, 2.5], 3.0, 'a'), True, True)
    """
    if depth > 32:
        raise NotPlain("nested too deeply")
    if value is None or isinstance(value, (bool, np.bool_)):
        return None if value is None else bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (complex, np.complexfloating)):
        return complex(value)
    if isinstance(value, str):
        return str.__str__(value)  # an exact str, whatever the subclass
    if isinstance(value, np.ndarray):
        a = np.array(value, subok=False, copy=True)
        if a.dtype.kind not in "biufc":
            raise NotPlain(f"an array of dtype {a.dtype}")
        return a
    if isinstance(value, dict):
        return {plain(k, depth + 1): plain(v, depth + 1) for k, v in dict.items(value)}
    if isinstance(value, (tuple, list)):
        items = [plain(v, depth + 1) for v in value]
        return items if isinstance(value, list) else tuple(items)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name), depth + 1) for f in dataclasses.fields(value)}
    raise NotPlain(f"a {type(value).__name__}")


_PLAIN_TYPES = (type(None), bool, int, float, complex, str)


def is_plain(value, depth: int = 0) -> bool:
    """Whether ``value`` is made only of exact built-in types and base numpy arrays (reads no attribute of it)."""
    t = _type(value)
    if t in _PLAIN_TYPES:
        return True
    if t is np.ndarray:
        return value.dtype.kind in "biufc"
    if depth > 64:
        return False
    if t is list or t is tuple:
        return all(is_plain(v, depth + 1) for v in value)
    if t is dict:
        return all(is_plain(k, depth + 1) and is_plain(v, depth + 1) for k, v in value.items())
    return False


# ------------------------------------------------------------------ while it runs


_DISPATCHER: list = []


def dispatcher_class():
    """numba's dispatcher class and the C ``__call__`` of its base, or None without numba (found once)."""
    if not _DISPATCHER:
        from .. import _core

        found = None
        if _core.HAVE_NUMBA:
            from numba.core import dispatcher

            found = dispatcher.Dispatcher, dispatcher._DispatcherBase.__call__
        _DISPATCHER.append(found)
    return _DISPATCHER[0]


_AUDITED = {"sys._getframe", "sys._current_frames", "gc.get_objects", "gc.get_referrers", "gc.get_referents", "code.__new__"}
_FRAME_ATTRIBUTES = {"tb_frame", "gi_frame", "cr_frame", "ag_frame"}
_ACTIVE: list = []  # the strict watch running now, for the audit hook


def install_audit_hook() -> None:
    """While a strict watch runs, reaching a frame (a traceback's, a generator's), the collector's lists, ctypes or
    a new code object is tampering, whatever the route (Python's audit hooks, PEP 578; once per process: a hook
    cannot be removed)."""

    def hook(event: str, args: tuple) -> None:
        watch = _ACTIVE[0] if _ACTIVE else None
        if watch is None:
            return
        if event in _AUDITED or event.startswith("ctypes.") or (event == "object.__getattr__" and args[1] in _FRAME_ATTRIBUTES):
            watch._tamper(f"it used {event}" + (f" ({args[1]})" if event == "object.__getattr__" else ""))
        elif event == "object.__setattr__" and args[1] == "__code__":
            watch._tamper("it replaced a function's code")

    sys.addaudithook(hook)


class Stopped(BaseException):
    """Raised into the reader's function in strict mode once a forbidden call or tampering is reported."""


class Watch:
    """Records the calls of forbidden functions while active (a context manager; also ``start``/``stop``).

    Parameters
    ----------
    table : Table
        What is forbidden (:func:`forbidden_table`).
    allowed : Table, optional
        Helpers the reader may call: whatever they call is their own.
    report : callable, optional
        ``report(kind, text)`` is called at once on the first hit (``"forbidden"``) and on tampering
        (``"tampered"``), before the reader's code can do anything about it (the grader writes it out).
    strict : bool
        The grader's mode: threads an earlier cell left running make the watch tampered, and once a hit or
        tampering is reported the reader's function is stopped (:class:`Stopped`). The exercises run in a
        Jupyter kernel, whose own threads are not the reader's.
    threads : set, optional
        Idents of threads that are the host's, not the reader's (strict mode).

    Attributes
    ----------
    hit : str or None
        The first forbidden function called.
    tampered : str or None
        What the reader did to the watch, if anything.
    """

    def __init__(self, table: Table, allowed: Table | None = None, report=None, strict: bool = False, threads=()):
        self.table, self.allowed, self.report = table, allowed, report
        self.strict, self.threads = strict, set(threads)
        self.hit: str | None = None
        self.tampered: str | None = None
        self.inside = 0  # depth of allowed helpers on the stack (calls they make are their own)
        self._dispatcher = None
        self._stopping = False

    # the profile function
    def __call__(self, frame, event, arg):
        if event == "call":
            code = frame.f_code
            if self.allowed is not None and self.allowed.code_name(code):
                self.inside += 1
            elif code in _TAMPER_CODES:
                self._tamper(f"it called threading.{code.co_name}")
            elif self.inside == 0 and self.hit is None:
                name = self.table.code_name(code)
                if name:
                    self.record(name)
        elif event == "return":
            if self.inside and self.allowed is not None and self.allowed.code_name(frame.f_code):
                self.inside -= 1
        elif event == "c_call" and frame.f_code not in _OWN:
            if any(arg is t for t in _TAMPER_BUILTINS):
                self._tamper(f"it called {getattr(arg, '__module__', None) or 'sys'}.{arg.__name__}")
            elif arg is _START_NEW_THREAD and not (frame.f_code is _THREAD_START and threading._profile_hook is self):
                self._tamper("it started a thread the watch cannot follow")

    def record(self, name: str) -> None:
        """Note a call of the forbidden ``name`` (the first one is reported)."""
        if self.hit is None:
            self.hit = name
            if self.report is not None:
                self.report("forbidden", name)
            if self.strict:
                raise Stopped(name)

    def _tamper(self, why: str) -> None:
        if self.tampered is None and self.table.ids:  # with nothing forbidden there is nothing to hide
            self.tampered = why
            if self.report is not None:
                self.report("tampered", why)
            if self.strict and not self._stopping:
                raise Stopped(why)

    def _kernel_call(self):
        table, base_call, watch = self.table, self._dispatcher[1], self

        def __call__(dispatcher, *args, **kwargs):
            if watch.inside == 0 and watch.hit is None:
                name = table.name(dispatcher)
                if name:
                    watch.record(name)
            return base_call(dispatcher, *args, **kwargs)

        return __call__

    def start(self) -> Watch:
        """Begin watching this thread, the threads it starts and the compiled kernels' calls."""
        self._dispatcher = dispatcher_class()
        if self._dispatcher is not None:
            self._dispatcher[0].__call__ = self._kernel_call()
        _thread_setprofile(self)
        _setprofile(self)
        if self.strict:
            others = set(_current_frames()) - self.threads - {_get_ident()}
            _ACTIVE[:] = [self]
            if others:
                self._tamper(f"{len(others)} thread(s) started before the call were running; the watch cannot see them")
        return self

    def stop(self) -> bool:
        """Stop watching; True if the watch stayed in place (nobody removed, replaced or read it)."""
        self._stopping = True
        _ACTIVE.clear()
        intact = _getprofile() is self and threading._profile_hook is self
        _setprofile(None)  # (its own c_call event comes after the verdict)
        _thread_setprofile(None)
        if self._dispatcher is not None:
            cls = self._dispatcher[0]
            intact = intact and getattr(cls.__dict__.get("__call__"), "__qualname__", "").endswith(
                "_kernel_call.<locals>.__call__"
            )
            if "__call__" in cls.__dict__:
                del cls.__call__
        if not intact:
            self._tamper("it switched the call watch off or replaced it")
        return self.tampered is None

    def __enter__(self):
        return self.start()

    def __exit__(self, *_exc):
        self.stop()
        return False


_OWN = {Watch.start.__code__, Watch.stop.__code__}  # the watch's own calls of sys.getprofile, sys._current_frames
