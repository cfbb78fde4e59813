"""The submission's side of the sandbox: run the cells, then make the calls the grader sends.

Started by :mod:`grading.sandbox` as ``python -I -c "..."`` in a fresh session, with the folder of
``twolink`` and ``grading`` links first on ``sys.path``. It reads JSON lines from the command pipe and
answers on the result pipe:

1. ``{"op": "start", ...}``: the limits, the folders it may read and write, the root to build and the
   user to become (a root grader), and the dotted names of the package functions the items forbid
   (each item's set derived from its reference in the grader, :func:`twolink.exercises._watch.derive`).
   The child enters its own root, imports what it needs, loads its private copy of the package's watcher
   and resolves the forbidden names (before any student code could replace them), confines itself
   (:mod:`grading.confine`) and answers with what it did; ``"imports": false`` starts a bare child that
   only parses; ``{"op": "parse", "text": ..., "manual": [...]}`` then reads a notebook file's text into
   plain data (:func:`notebook_cells`), so that no parser ever runs on a submission's bytes in the grader;
2. ``{"op": "cell", "index": i, "source": ...}``: one code cell, run in one IPython namespace; a cell
   that raises is reported (``error``) and the next one runs, like nbgrader's ``allow_errors``. With
   ``"watch": [names], "until": [functions]`` (items derived by hand) the cell runs under the package's watch
   (non-strict: it records, it does not stop the cell), and the answer says which forbidden function it called
   (``called``), whether the watch stayed in place (``watched``) and whether every function of ``until`` is now
   defined (``defined``); from then on (:meth:`Child.pin`) each cell's answer lists the names it rebound among
   those functions and the globals they read (``rebound``);
3. ``{"op": "call", "function": name, "args": [...], "forbidden": [...]}``: after the cells, one call of
   the student's function under the package's watch (:class:`twolink.exercises._watch.Watch`, strict):
   the arguments are decoded, the names the function uses looked up, the function called and its result
   encoded, all inside the watch; a forbidden call or tampering is answered at once, before the student's
   code can undo it; the answer carries the encoded result (plain JSON values only), or the error, and
   which forbidden function was called;
4. ``{"op": "value", "name": ...}``: the value a variable holds after the cells.

Every answer echoes the request's ``nonce``. The hidden tests, the expected values and the comparisons
never come here: they stay in the grader's process.
"""

from __future__ import annotations

import dis
import gc
import importlib.util
import json
import os
import pkgutil
import signal
import sys
import types

from grading import codec, confine

_dumps, _write = json.dumps, os.write  # taken before any cell runs: a cell may replace json.dumps or os.write
_settrace, _setprofile = sys.settrace, sys.setprofile
_gc_collect, _gc_enable, _gc_disable = gc.collect, gc.enable, gc.disable
_SIGNALS = set(signal.valid_signals()) - {signal.SIGKILL, signal.SIGSTOP}


def resolve(dotted: str):
    """The object a dotted name such as ``twolink.dynamics.mass_matrix`` names (longest importable module).

    Raises ``LookupError`` if there is none (e.g. a module of a newer package version).
    """
    try:
        return pkgutil.resolve_name(dotted)
    except (ImportError, AttributeError, ValueError):
        raise LookupError(f"{dotted} names nothing in this Python") from None


def private_watcher():
    """A copy of the package's watcher (``twolink/exercises/_watch.py``) that no cell can import or patch.

    The same source as the formative checks' watch, loaded once more under a name of its own and kept out of
    ``sys.modules``: a cell that replaces ``twolink.exercises._watch.Watch`` changes the checks' copy only.
    """
    import twolink.exercises._watch as shared

    spec = importlib.util.spec_from_file_location("twolink.exercises._grading_watch", shared.__file__)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # while it runs (dataclasses look their module up), then out of reach
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[spec.name]
    module.dispatcher_class()  # numba's dispatcher class, found now (a cell could hide it later)
    module.install_audit_hook()
    return module


def _text(source) -> str | None:
    """A cell's source as nbformat allows it (a string, or a list of strings), else None."""
    if isinstance(source, str):
        return source
    if isinstance(source, list) and all(isinstance(line, str) for line in source):
        return "".join(source)
    return None


def notebook_cells(text: str, grade_ids: list[str]) -> dict:
    """What the grader needs of a notebook file, as plain data: run in the child, on the submission's bytes.

    ``cells`` are ``[number, source]`` of the code cells, numbered as Jupyter shows them (the ordinal
    among code cells); ``answers`` the text of the cells whose nbgrader ``grade_id`` is in ``grade_ids``;
    ``notes`` one line per cell that cannot be run; ``error`` one of ``"json"``, ``"notebook"`` (the grader
    turns it into words; nothing of the file's content goes back in it).

    Examples
    --------
    >>> nb = '{"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": ['
    >>> nb += '{"cell_type": "markdown", "metadata": {}, "source": "# T"}, '
    >>> nb += '{"cell_type": "code", "metadata": {}, "source": ["x = ", "1"], "outputs": [], "execution_count": null}, '
    >>> nb += '{"cell_type": "code", "metadata": {}, "source": 5, "outputs": [], "execution_count": null}]}'
    >>> notebook_cells(nb, [])
    {'cells': [[1, 'x = 1']], 'answers': {}, 'notes': ['code cell 2: its source is not text; it was not run'], 'error': None}
    >>> notebook_cells("{not json", [])["error"]
    'json'
    """
    answer = {"cells": [], "answers": {}, "notes": [], "error": None}
    try:
        raw = json.loads(text)
    except (ValueError, RecursionError):
        return {**answer, "error": "json"}
    try:
        if raw["nbformat"] != 4:  # an older notebook: nbformat converts it (a version 4 file needs no import of it)
            import nbformat

            raw = nbformat.reads(text, as_version=4)
        cells = list(raw["cells"])
    except Exception:  # any structure that is not a notebook nbformat can make a version-4 notebook of
        return {**answer, "error": "notebook"}
    number = 0
    for cell in cells:
        if not isinstance(cell, dict):
            continue
        source = _text(cell.get("source"))
        if cell.get("cell_type") == "code":
            number += 1
            if source is None:
                answer["notes"].append(f"code cell {number}: its source is not text; it was not run")
            else:
                answer["cells"].append([number, source])
        meta = cell.get("metadata")
        meta = meta.get("nbgrader") if isinstance(meta, dict) else None
        grade_id = meta.get("grade_id") if isinstance(meta, dict) else None
        if isinstance(grade_id, str) and grade_id in grade_ids and source is not None:
            answer["answers"].setdefault(grade_id, source)
    return answer


_GLOBAL_LOADS = {"LOAD_GLOBAL", "LOAD_NAME", "STORE_GLOBAL", "DELETE_GLOBAL"}


def global_names(functions, namespace: dict) -> set[str]:
    """The global names that ``functions`` read, and the notebook's own functions they name read, transitively.

    Only names looked up as globals (not attributes); a function counts as the notebook's own when its globals are
    ``namespace``. A name not bound yet is in the set too (a later cell that binds it rebinds what the function reads).

    Examples
    --------
    >>> K = 2
    >>> def h(x):
    ...     return K * x
    >>> def f(q):
    ...     return [h(v) + len(q) for v in q]
    >>> sorted(global_names([f], globals()))
    ['K', 'h', 'len']
    """
    found, todo, seen = set(), list(functions), set()
    while todo:
        f = todo.pop()
        code = getattr(f, "__code__", None)
        if id(f) in seen or not isinstance(code, types.CodeType) or getattr(f, "__globals__", None) is not namespace:
            continue
        seen.add(id(f))
        stack = [code]
        while stack:
            c = stack.pop()
            stack += [k for k in c.co_consts if isinstance(k, types.CodeType)]
            for ins in dis.get_instructions(c):
                if ins.opname in _GLOBAL_LOADS and isinstance(ins.argval, str):
                    found.add(ins.argval)
                    todo.append(namespace.get(ins.argval))
    return found


def library_roots() -> tuple[str, ...]:
    """The folders whose code is the libraries' and the package's, not the submission's (Python's, the venv's, twolink's)."""
    import twolink

    roots = {sys.prefix, sys.base_prefix, sys.exec_prefix, os.path.dirname(os.path.realpath(twolink.__file__))}
    return tuple(os.path.realpath(r) + os.sep for r in roots)


def cell_watch(watcher, table, threads, roots: tuple[str, ...]):
    """The package's watch (``watcher.Watch``, non-strict) for a cell that derives a function by hand.

    The same watch as a call's, but a library's own look at frames or the collector's lists (``namedtuple``,
    ``warnings`` and sympy's ``lambdify`` call ``sys._getframe``) is not the notebook's tampering: those calls count
    only when the notebook's code makes them (code from a file outside ``roots``, or compiled from a cell).
    """
    benign = {id(f) for f in (sys._getframe, gc.get_objects, gc.get_referrers, gc.get_referents)}
    library: dict[int, tuple] = {}  # id(code) -> (code, whether it is a library's)

    def of_library(code) -> bool:
        known = library.get(id(code))
        if known is None or known[0] is not code:
            name = code.co_filename
            known = (code, os.path.isabs(name) and os.path.realpath(name).startswith(roots))
            library[id(code)] = known
        return known[1]

    class CellWatch(watcher.Watch):
        def __call__(self, frame, event, arg):
            if event == "c_call" and id(arg) in benign and of_library(frame.f_code):
                return None
            return super().__call__(frame, event, arg)

    return CellWatch(table, threads=threads)


def forget_cached(table) -> None:
    """Empty the caches of the table's cached functions (``functools.lru_cache``: ``symbolic.derive``): a call that a
    cache answers runs no Python code, which a profiler would not see; emptied, the call runs the function's code."""
    for obj in table.keep:
        clear = getattr(obj, "cache_clear", None)
        if callable(clear):
            clear()


def _binding(value) -> tuple:
    """What a rebinding changes: the object, and a function's code (a cell may swap ``f.__code__``)."""
    return id(value), id(getattr(value, "__code__", None))


class Child:
    """The command loop (see the module docstring)."""

    def __init__(self, cmd_fd: int, res_fd: int):
        self.commands = os.fdopen(cmd_fd, "r", encoding="utf-8")
        self.res_fd = res_fd
        self.shell = None
        self.watcher = None
        self.forbidden: dict[str, object] = {}
        self.threads: set[int] = set()
        self.pinned: dict[str, tuple] | None = None  # after the cells derived by hand: name -> its binding then
        self._missing = object()

    def reply(self, message: dict) -> None:
        data = (_dumps(message, allow_nan=False) + "\n").encode("utf-8")
        while data:
            data = data[_write(self.res_fd, data) :]

    def start(self, msg: dict) -> dict:
        done = [confine.enter_root(work=msg["work"], **msg["root"])] if msg["root"] else []
        done.append(confine.set_limits(msg["cpu_seconds"], msg["memory_mb"], msg["file_mb"]))
        done.append(confine.drop_user(*msg["user"]) if msg["user"] else f"uid {os.geteuid()} (the grader's own user)")
        if msg["imports"]:  # as the grading user: what the imports create (numba's cache folder) is its own
            self.load(msg["forbidden"])
        done += [confine.landlock(msg["read"], msg["write"]), confine.seccomp()]
        os.chdir(msg["work"])
        return {"sandbox": done}

    def load(self, forbidden: list[str]) -> None:
        """Import IPython and the package, and note the forbidden functions' code before any student code runs."""
        from IPython.core.interactiveshell import InteractiveShell
        from traitlets.config import Config

        config = Config()
        config.HistoryManager.enabled = False  # no history thread: Landlock binds only the threads that exist after it
        self.shell = InteractiveShell.instance(config=config)
        self.watcher = private_watcher()
        self.forbidden = {}
        for dotted in forbidden:  # resolved now, before any cell could replace what the names name
            try:
                self.forbidden[dotted] = resolve(dotted)
            except LookupError:  # the grader sends only names it could resolve; the same package, so not expected
                continue
        self.threads = set(sys._current_frames())  # the child's own threads; any other is a cell's
        self.roots = library_roots()
        for name in [m for m in sys.modules if m == "grading" or m.startswith("grading.")]:
            del sys.modules[name]  # a cell that imports grading.child gets a fresh copy, not this one

    def parse(self, msg: dict) -> dict:
        return notebook_cells(msg["text"], msg["manual"])

    def cell(self, msg: dict) -> dict:
        watch = None
        if msg.get("watch"):  # a cell that derives a function by hand: the package's watch records what it calls
            w = self.watcher
            table = w.forbidden_table([obj for name, obj in self.forbidden.items() if name in msg["watch"]])
            forget_cached(table)
            watch = cell_watch(w, table, self.threads, self.roots).start()
        try:
            result = self.shell.run_cell(msg["source"], store_history=False)
        finally:
            intact = watch.stop() if watch is not None else True
            _settrace(None)  # a trace or profile function lives as long as its cell: none runs in the child's own code
            _setprofile(None)
        error = result.error_before_exec or result.error_in_exec
        sys.stdout.flush()
        answer = {"error": None if error is None else f"{type(error).__name__}: {error}"[:500]}
        if watch is not None:
            answer.update(called=watch.hit, watched=intact and watch.tampered is None)
            answer["defined"] = all(callable(self.shell.user_ns.get(f)) for f in msg.get("until", []))
            if answer["defined"]:
                self.pin(msg["until"])
        elif self.pinned is not None:
            answer["rebound"] = self.rebound()
        return answer

    def pin(self, functions: list[str]) -> None:
        """Note the bindings of ``functions`` and of every global name they read (:func:`global_names`)."""
        ns = self.shell.user_ns
        names = set(functions) | global_names([ns[f] for f in functions], ns)
        self.pinned = {n: _binding(ns.get(n, self._missing)) for n in sorted(names)}

    def rebound(self) -> list[str]:
        """The pinned names whose binding changed since :meth:`pin` (re-pinned to the new bindings)."""
        ns, changed = self.shell.user_ns, []
        for name, was in self.pinned.items():
            now = _binding(ns.get(name, self._missing))
            if now != was:
                changed.append(name)
                self.pinned[name] = now
        return changed

    def call(self, msg: dict) -> dict:
        """One watched call: the decoding of the arguments, the names the function uses, the call and the
        encoding of its result all run inside the watch; a forbidden call or tampering is reported on the
        result pipe the moment it happens (the grader takes the first answer with the request's nonce)."""
        _settrace(None)  # a trace or profile function a cell left behind must not run in what follows
        _setprofile(None)
        func = self.shell.user_ns.get(msg["function"])
        if not callable(func):
            return {"error": f"the notebook defines no function {msg['function']!r}"}
        w, nonce, sent = self.watcher, msg["nonce"], []

        def report(kind: str, text: str) -> None:
            if not sent:
                sent.append(kind)
                found = [text] if kind == "forbidden" else []
                self.reply({"nonce": nonce, "forbidden": found, "intact": kind == "forbidden", "error": None})

        table = w.forbidden_table([obj for name, obj in self.forbidden.items() if name in msg["forbidden"]])
        forget_cached(table)
        watch = w.Watch(table, report=report, strict=True, threads=self.threads)
        encoded, error = None, None
        try:
            watch.start()
            hit = w.names_used(func, table)
            if hit:
                watch.record(hit)
            value = func(*codec.decode(msg["args"], trusted_types=True))
            encoded = codec.encode(value)
            del value
        except w.Stopped:  # reported already; the answer below is stale
            error = "stopped by the call watch"
        except codec.CodecError as exc:
            error = f"its result cannot be graded: {exc}"
        except BaseException as exc:  # the student's function may raise anything, KeyboardInterrupt included
            error = f"raised {type(exc).__name__}: {exc}"[:500]
            del exc
        try:
            del func
            _gc_collect()  # finalizers of what the call left run now, watched
            _gc_disable()
            signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)  # no handler of a cell's runs until the reply is out
        except BaseException:  # a finalizer of the student's raised: the watch still stops below
            pass
        intact = watch.stop()
        try:
            if error is None and not w.is_plain(encoded):
                encoded, error = None, "its result cannot be graded: it is not made of plain values"
            answer = {"forbidden": [watch.hit] if watch.hit else [], "intact": intact, "error": error}
            if error is None:
                answer["value"] = encoded
            self.reply({"nonce": nonce, **answer})
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)
            _gc_enable()
        return None

    def value(self, msg: dict) -> dict:
        if msg["name"] not in self.shell.user_ns:
            return {"error": f"the notebook defines no variable {msg['name']!r}"}
        return self.encoded(self.shell.user_ns[msg["name"]])

    @staticmethod
    def encoded(value) -> dict:
        try:
            return {"value": codec.encode(value)}
        except (codec.CodecError, RecursionError) as exc:
            return {"error": f"its result cannot be graded: {exc}"}

    def loop(self) -> None:
        handlers = {"start": self.start, "parse": self.parse, "cell": self.cell, "call": self.call, "value": self.value}
        while True:
            try:
                line = self.commands.readline()
                if not line:
                    return
                msg = json.loads(line)
                if msg["op"] == "bye":
                    return
                answer = handlers[msg["op"]](msg)
                if answer is not None:  # (a call replies itself)
                    self.reply({"nonce": msg["nonce"], **answer})
            except KeyboardInterrupt:  # a late interrupt meant for a cell: the grader has moved on
                continue


def main(cmd_fd: int, res_fd: int) -> None:
    """Entry point of the sandboxed process."""
    sys.stdin = open(os.devnull)
    Child(cmd_fd, res_fd).loop()
    sys.stdout.flush()
    os._exit(0)
