"""The exercises' registry and their checks (the chapters' modules register into it; see :mod:`twolink.exercises`)."""

from __future__ import annotations

import inspect
import math
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..params import RobotParams
from ._arms import random_arm
from ._compare import close
from ._watch import NotPlain, Watch, derive, forbidden_table, names_used, plain

__all__ = ["Exercise", "register", "check", "verdict", "describe", "exercise_ids", "random_arm", "arm"]


@dataclass(frozen=True)
class Exercise:
    """One exercise: what it asks, how it is checked (private to the package: no answers here).

    Parameters
    ----------
    id : str
        ``"chapter.number"``, e.g. ``"1.2"``.
    title : str
        Short description shown in the verdict.
    ask : str
        What to write: a value with its units, or a function's signature, returns and units.
    expected : callable
        ``expected(p)`` gives the value the check compares with on the arm ``p`` (a
        :class:`~twolink.RobotParams`); for a code exercise ``expected()`` gives the package's
        function with the exercise's signature.
    atol, rtol : float
        Tolerances (``numpy.allclose``); by default none (exact).
    hint : str
        Shown only after a wrong answer.
    mistakes : callable, optional
        ``mistakes(p)`` gives ``{message: wrong value}`` of likely mistakes on the arm ``p`` (numeric),
        or ``mistakes()`` gives ``{message: wrong function}`` (code).
    cases : callable, optional
        Makes this a code exercise: ``cases(rng)`` returns one tuple of arguments.
    forbidden : callable, optional
        ``forbidden()`` gives the package functions (objects) this exercise asks the reader to write; what
        they call, and the compiled copies of it, are forbidden with them (:func:`~twolink.exercises._watch.derive`).
    judge : callable, optional
        A specification: ``judge(answer, p)`` on the arm ``p`` returns ``None`` (met), ``("blank", text)`` or
        ``("wrong", text)``.
    n_cases : int
        How many random inputs a code exercise is checked on.
    allowed : callable, optional
        ``allowed()`` gives helpers the reader may call although they call forbidden functions themselves.
    """

    id: str
    title: str
    ask: str
    expected: Callable[[], object] | None = None
    atol: float = 0.0
    rtol: float = 0.0
    hint: str = ""
    mistakes: Callable[[], dict] | None = None
    cases: Callable[[np.random.Generator], tuple] | None = None
    forbidden: Callable[[], tuple] | None = None
    judge: Callable[[object], tuple | None] | None = None
    n_cases: int = 20
    allowed: Callable[[], tuple] | None = None

    @property
    def is_code(self) -> bool:
        """Whether the answer is a function (checked on random inputs)."""
        return self.cases is not None


_REGISTRY: dict[str, Exercise] = {}


def register(ex_id: str, title: str, ask: str, expected=None, **fields) -> Exercise:
    """Add the exercise of these :class:`Exercise` fields to the registry (ids are unique).

    ``expected`` may name a public package function instead (``"dynamics.mass_matrix"``), looked up when the
    check runs; ``forbidden`` and ``allowed`` are callables that give the objects themselves. A code exercise
    needs its forbidden functions.
    """
    for key in ("forbidden", "allowed"):
        if key in fields and not callable(fields[key]):
            raise ValueError(f"exercise {ex_id}: {key} must be a callable giving package objects, not {fields[key]!r}")
    ex = Exercise(ex_id, title, ask, _lazy(expected), **fields)
    if ex.id in _REGISTRY:
        raise ValueError(f"exercise {ex.id} is already registered")
    if ex.is_code and ex.forbidden is None:
        raise ValueError(f"code exercise {ex.id} must name the package functions it asks the reader to write")
    if (ex.expected is None) == (ex.judge is None):
        raise ValueError(f"exercise {ex.id} needs exactly one of expected and judge")
    _REGISTRY[ex.id] = ex
    return ex


def _lazy(value):
    """``value``, or for the name of a public package function a callable that looks it up."""
    if isinstance(value, str):
        return lambda: pkgutil.resolve_name(f"twolink.{value}")
    return value


def arm(rng) -> RobotParams:
    """Two cases in five the course's arm, else one of the one table's other arms (:func:`~twolink.exercises._arms.random_arm`)."""
    return RobotParams() if rng.random() < 0.4 else random_arm(rng)


def exercise_ids() -> list[str]:
    """The ids of all exercises, in order.

    Examples
    --------
    >>> exercise_ids()[:3]
    ['1.1', '1.2', '1.3']
    """
    return sorted(_REGISTRY, key=lambda k: tuple(int(n) for n in k.split(".")))


def describe(ex_id: str) -> str:
    """What exercise ``ex_id`` asks you to write.

    Parameters
    ----------
    ex_id : str

    Examples
    --------
    >>> describe("1.4")
    'Exercise 1.4 (the inertia matrix A(q) from the centre-of-mass Jacobians): write inertia_matrix(q, p) -> A, a 2 x 2 array (kg m^2), q in rad'
    """
    ex = _get(ex_id)
    return f"Exercise {ex.id} ({ex.title}): write {ex.ask}"


def _get(ex_id: str) -> Exercise:
    try:
        return _REGISTRY[ex_id]
    except KeyError:
        raise ValueError(f"no exercise {ex_id!r}; known: {exercise_ids()}") from None


# ------------------------------------------------------------------ comparing values


def describe_value(value) -> str:
    if value is None:
        return "None"
    if isinstance(value, (bool, np.bool_)):
        return f"the truth value {bool(value)}"
    if isinstance(value, str):
        return f"the string {value[:40]!r}"
    if callable(value):
        return f"the function {getattr(value, '__name__', type(value).__name__)}"
    try:
        a = np.asarray(value, dtype=float)
        return f"{type(value).__name__} of shape {a.shape}" if a.ndim else f"the number {float(a):.6g}"
    except (TypeError, ValueError):
        return f"a {type(value).__name__}"


def _shape_text(shape: tuple) -> str:
    return "a number" if shape == () else f"an array of shape {shape} (a list, tuple or numpy array)"


def compare(a, ref, atol: float, rtol: float, mistakes=()) -> tuple[str, str] | None:
    """``None`` if the number or array ``a`` matches ``ref``, else ``(kind, what is off)``; kind is "blank", "wrong" or
    "named" (a known mistake: its message says what is off, so :func:`check` adds no hint).

    ``mistakes`` are ``(message, wrong value)`` pairs: an answer close to a wrong value gets its message.

    Examples
    --------
    >>> compare([1.0, 2.0], np.array([1.0, 2.0]), 0.0, 1e-6) is None
    True
    >>> compare(True, 1.0, 0.0, 1e-6)
    ('blank', 'expected a number, got the truth value True')
    >>> compare(np.degrees(0.3), 0.3, 0.0, 1e-6)[1]
    'this looks like degrees where radians were asked for (a factor 180/pi)'
    """
    mistakes = list(mistakes)
    if a is None:
        return "blank", "nothing answered yet (the answer is still None)"
    if isinstance(a, (bool, np.bool_, str, bytes, dict, set)) or callable(a):
        return "blank", f"expected {_shape_text(np.shape(ref))}, got {describe_value(a)}"
    try:
        x = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        return "blank", f"expected {_shape_text(np.shape(ref))}, got {describe_value(a)} that is not numeric"
    r = np.asarray(ref, dtype=float)
    if x.shape != r.shape:
        return "blank", f"expected {_shape_text(r.shape)}, got {_shape_text(x.shape)}"
    if close(x, r, atol, rtol):
        return None
    if not np.all(np.isfinite(x) | (np.isnan(x) & np.isnan(r))):
        return "wrong", "the answer holds NaN or inf"
    off = _what_is_off(x, r, atol, rtol, mistakes)
    return ("named" if any(off == m for m, _ in mistakes) else "wrong"), off


def _what_is_off(x: np.ndarray, r: np.ndarray, atol: float, rtol: float, mistakes) -> str:
    for message, wrong in mistakes:
        if close(x, wrong, atol, rtol):
            return message
    if r.ndim == 2 and x.shape == r.T.shape and np.allclose(x.T, r, atol=atol, rtol=rtol):
        if np.allclose(r.T, -r, atol=atol, rtol=rtol):
            return "the matrix is transposed (for this matrix that is also its negative: which index is the row?)"
        return "the matrix is transposed"
    if np.allclose(-x, r, atol=atol, rtol=rtol):
        return "the sign is the other way round"
    for factor, unit in ((180.0 / math.pi, "degrees where radians"), (math.pi / 180.0, "radians where degrees")):
        if np.allclose(x, factor * r, atol=atol * factor, rtol=rtol):
            return f"this looks like {unit} were asked for (a factor 180/pi)"
    if r.size == 1:
        return f"the value is too {'large' if float(x) > float(r) else 'small'}"
    big = np.abs(r) > 1e-12
    if np.any(big) and np.all(np.abs(x[big]) > 1e-300):
        k = np.ravel(x[big] / r[big])
        if np.allclose(x, k[0] * r, atol=atol, rtol=rtol):
            return f"off by a constant factor ({'too large' if abs(k[0]) > 1 else 'too small'}: a unit, or a factor left out?)"
    return "the value is off"


# ------------------------------------------------------------------ code exercises


def _fmt(v) -> str:
    if v is None or isinstance(v, str):
        return repr(v)
    try:
        return np.array2string(np.asarray(v, dtype=float), precision=5, suppress_small=True, separator=", ")
    except (TypeError, ValueError):
        return repr(v)[:60]


def _show_args(args: tuple) -> str:
    return "(" + ", ".join(type(a).__name__ if hasattr(a, "__dataclass_fields__") else _fmt(a) for a in args) + ")"


def _compare_result(got, want, ex: Exercise, wrongs) -> tuple[str, str] | None:
    if want is None or isinstance(want, str):
        if (want is None and got is None) or (isinstance(got, str) and isinstance(want, str) and got.strip().lower() == want):
            return None
        message = next((m for m, w in wrongs if isinstance(w, str) and isinstance(got, str) and w == got.strip().lower()), None)
        if want is None and message is None:
            message = "nothing is in range here (d = theta = 1000): the answer is None"
        return ("named", message) if message else ("wrong", "the answer is not the right one")
    if got is None:
        return "wrong", "your function returned None here"
    return compare(got, want, ex.atol, ex.rtol, [(m, w) for m, w in wrongs if w is not None and not isinstance(w, str)])


def _call_refused(ex: Exercise, fn, forbidden) -> tuple[str, str] | None:
    """Why ``fn`` is refused before it runs: it is, or names, a function the exercise asks for, or takes other arguments."""
    name = forbidden.name(fn)
    if name:
        return "wrong", f"this is {name} itself, the function this exercise asks you to write"
    name = names_used(fn, forbidden)
    if name:
        return "wrong", f"your function calls {name}, the function this exercise asks you to write"
    try:
        inspect.signature(fn).bind(*ex.cases(np.random.default_rng(0)))
    except TypeError as exc:
        return "blank", f"the function must be callable as {ex.ask.split(' -> ')[0]} ({exc})"
    except ValueError:  # builtins without a signature
        pass
    return None


def _check_code(ex: Exercise, fn) -> tuple[str, str] | None:
    if not callable(fn):
        return "blank", f"expected a function, got {describe_value(fn)}"
    helpers = tuple(ex.allowed()) if ex.allowed else ()
    forbidden = forbidden_table([f for f in derive(tuple(ex.forbidden())) if not any(f is h for h in helpers)])
    refused = _call_refused(ex, fn, forbidden)
    if refused:
        return refused
    allowed = forbidden_table(helpers) if helpers else None
    ref_fn, rng = ex.expected(), np.random.default_rng(12345)
    mistakes = ex.mistakes().items() if ex.mistakes else ()
    nothing = True  # every call so far returned None
    for _ in range(ex.n_cases):
        args = ex.cases(rng)
        want = ref_fn(*args)
        with Watch(forbidden, allowed) as watch:  # the result is copied to plain values inside the watch
            try:
                raw = fn(*args)
                try:
                    got = plain(raw)
                except NotPlain:
                    got = NotPlain(describe_value(raw))
                del raw
            except NotImplementedError:
                return "blank", "the function is still the blank (it raises NotImplementedError)"
            except Exception as exc:  # the reader's code: report what it raised, where
                got = exc
        if watch.hit:
            return "wrong", f"your function calls {watch.hit}, the function this exercise asks you to write"
        if watch.tampered:
            return "wrong", f"while your function ran, {watch.tampered}, so its calls could not be checked"
        if isinstance(got, NotPlain):
            return "blank", f"for the input {_show_args(args)} your function returned {got}, not numbers, arrays or strings"
        if isinstance(got, Exception):
            return "wrong", f"for the input {_show_args(args)} your function raised {type(got).__name__}: {got}"
        nothing = nothing and got is None
        if nothing and want is not None:
            return "blank", "your function returned None (is the body still the blank, or a return missing?)"
        off = _compare_result(got, want, ex, [(m, w(*args)) for m, w in mistakes])
        if off is not None:
            return off[0], f"for the input {_show_args(args)}: {off[1]} (expected {_fmt(want)}, got {_fmt(got)})"
    return None


# ------------------------------------------------------------------ the verdict


def _evaluate(ex_id: str, answer, p: RobotParams | None) -> tuple[str, str] | None:
    """``None`` if ``answer`` is right on the arm ``p`` (default: the course's), else ``("blank" | "wrong", what is off)``."""
    ex = _get(ex_id)
    if p is not None and not isinstance(p, RobotParams):
        raise ParameterError(f"check's third argument is the arm the answer is for, a RobotParams, got {describe_value(p)}")
    p = RobotParams() if p is None else p
    if ex.judge is not None:
        return ex.judge(answer, p)
    if ex.is_code:
        return _check_code(ex, answer)
    return compare(answer, ex.expected(p), ex.atol, ex.rtol, ex.mistakes(p).items() if ex.mistakes else ())


def verdict(ex_id: str, answer, p: RobotParams | None = None) -> str | None:
    """What is off in ``answer`` to exercise ``ex_id`` on the arm ``p``, or ``None`` if it is right (no printing, no hint).

    Parameters
    ----------
    ex_id : str
    answer : object
    p : RobotParams, optional
        The arm the answer was computed for (default: the course's, ``RobotParams()``); a code exercise is checked on
        arms of its own.

    Examples
    --------
    >>> verdict("1.1", "forty")
    "expected an array of shape (2,) (a list, tuple or numpy array), got the string 'forty'"
    >>> verdict("1.1", True)
    'expected an array of shape (2,) (a list, tuple or numpy array), got the truth value True'
    """
    off = _evaluate(ex_id, answer, p)
    return None if off is None else off[1]


def check(ex_id: str, answer, p: RobotParams | None = None) -> None:
    """Check ``answer`` to exercise ``ex_id`` and print the verdict (one line; returns nothing).

    Parameters
    ----------
    ex_id : str
        The exercise, e.g. ``"1.2"``.
    answer : object
        A number or array as the exercise asks, a function for a code exercise, or the object a
        specification asks for.
    p : RobotParams, optional
        The arm the answer was computed for: the chapter's arm ``P`` (or ``p``). Default: the course's arm.

    Examples
    --------
    >>> check("1.1", None)
    Exercise 1.1 (gravity torques at q = (45, 0) deg): not yet: nothing answered yet (the answer is still None). Write [G1, G2] in N m.
    >>> check("1.1", [1.0, 2.0])  # doctest: +ELLIPSIS
    Exercise 1.1 (gravity torques at q = (45, 0) deg): not yet: the value is off. Hint: ...
    """
    ex = _get(ex_id)
    off = _evaluate(ex_id, answer, p)
    head = f"Exercise {ex.id} ({ex.title}):"
    if off is None:
        print(f"{head} correct.")
    elif off[0] == "blank":
        print(f"{head} not yet: {off[1]}. Write {ex.ask}.")
    else:
        print(f"{head} not yet: {off[1]}." + (f" Hint: {ex.hint}" if ex.hint and off[0] == "wrong" else ""))
