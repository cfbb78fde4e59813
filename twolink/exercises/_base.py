"""The exercise registry and its checks: :class:`Exercise`, :func:`register`, :func:`check` (read :mod:`twolink.exercises` first).

The chapters' modules (``ch1`` ... ``ch5``) register their exercises here on import; the
package :mod:`twolink.exercises` imports them and is where a notebook imports :func:`check` from.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["Exercise", "EXERCISES", "register", "check", "solution", "verdict"]


@dataclass(frozen=True)
class Exercise:
    """One exercise with its reference solution.

    Parameters
    ----------
    id : str
        ``"chapter.number"``, e.g. ``"1.2"``.
    title : str
        Short description shown in the verdict.
    solution : callable
        ``solution()`` returns the reference answer (computed with twolink). For a code
        exercise it returns the reference *function*.
    atol, rtol : float
        Tolerances for numeric answers (``numpy.allclose``); booleans and strings must match exactly.
    hint : str
        Shown when an answer is wrong.
    wrong : callable, optional
        ``wrong()`` returns a plausible wrong answer (a value, or a function for a code
        exercise), used by the tests to show the check can fail.
    cases : callable, optional
        Makes this a code exercise: ``cases(rng)`` returns one tuple of arguments for the
        reader's function, drawn with the ``numpy.random.Generator`` ``rng``.
    signature : str
        The function the reader writes, e.g. ``"ik_both(x, y, p) -> (q_down, q_up)"``.
    n_cases : int
        How many random inputs a code exercise is checked on.

    Examples
    --------
    >>> ex = Exercise("0.1", "one plus one", lambda: 2.0)
    >>> ex.solution(), ex.is_code
    (2.0, False)
    """

    id: str
    title: str
    solution: Callable[[], object]
    atol: float = 0.0
    rtol: float = 1e-3
    hint: str = ""
    wrong: Callable[[], object] | None = None
    cases: Callable[[np.random.Generator], tuple] | None = None
    signature: str = ""
    n_cases: int = 20

    @property
    def is_code(self) -> bool:
        """Whether the answer is a function (checked on random inputs)."""
        return self.cases is not None


EXERCISES: dict[str, Exercise] = {}


def register(ex: Exercise) -> Exercise:
    """Add ``ex`` to :data:`EXERCISES` (ids are unique).

    Parameters
    ----------
    ex : Exercise

    Examples
    --------
    >>> "1.1" in EXERCISES
    True
    """
    if ex.id in EXERCISES:
        raise ValueError(f"exercise {ex.id} is already registered")
    if ex.is_code and not ex.signature:
        raise ValueError(f"code exercise {ex.id} needs a signature")
    EXERCISES[ex.id] = ex
    return ex


def solution(ex_id: str):
    """The reference answer of exercise ``ex_id`` (a function for a code exercise).

    Parameters
    ----------
    ex_id : str

    Examples
    --------
    >>> solution("1.1").shape
    (2,)
    """
    return _get(ex_id).solution()


def _get(ex_id: str) -> Exercise:
    try:
        return EXERCISES[ex_id]
    except KeyError:
        raise ValueError(f"no exercise {ex_id!r}; known: {sorted(EXERCISES)}") from None


def _describe(value) -> str:
    if value is None:
        return "None"
    if isinstance(value, str):
        return f"the string {value[:40]!r}"
    if callable(value):
        return f"the function {getattr(value, '__name__', type(value).__name__)}"
    try:
        a = np.asarray(value, dtype=float)
        return f"{type(value).__name__} of shape {a.shape}" if a.ndim else f"the number {float(a):.6g}"
    except (TypeError, ValueError):
        return f"a {type(value).__name__}"


def _expected(ref) -> str:
    if isinstance(ref, (bool, np.bool_)):
        return "True or False"
    if isinstance(ref, str):
        return "a string (one of the words the exercise names)"
    shape = np.shape(ref)
    return "a number" if shape == () else f"an array of shape {shape} (a list or numpy array)"


def _compare(a, ref, atol: float, rtol: float) -> str | None:
    """``None`` if ``a`` matches ``ref``, else what is off."""
    if isinstance(ref, (bool, np.bool_)):
        if not isinstance(a, (bool, np.bool_)):
            return f"expected {_expected(ref)}, got {_describe(a)}"
        return None if bool(a) == bool(ref) else "the truth value is the other way round"
    if isinstance(ref, str):
        if not isinstance(a, str):
            return f"expected {_expected(ref)}, got {_describe(a)}"
        return None if a.strip().lower() == ref.lower() else f"{a!r} is not the right word"
    if a is None or isinstance(a, (str, bytes, dict, set)) or callable(a):
        return f"expected {_expected(ref)}, got {_describe(a)}"
    try:
        x = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        return f"expected {_expected(ref)}, got {_describe(a)} that is not numeric"
    r = np.asarray(ref, dtype=float)
    if x.shape != r.shape:
        return f"expected {_expected(ref)}, got shape {x.shape}"
    if not np.all(np.isfinite(x)):
        return "the answer holds NaN or inf"
    if np.allclose(x, r, atol=atol, rtol=rtol):
        return None
    if np.allclose(-x, r, atol=atol, rtol=rtol):
        return "the sign is the other way round"
    if r.ndim == 2 and x.shape == r.T.shape and np.allclose(x.T, r, atol=atol, rtol=rtol):
        return "the matrix is transposed"
    big = np.abs(r) > 1e-12
    if np.any(big):
        k = float(np.ravel(x[big] / r[big])[0])
        if k != 0.0 and np.allclose(x, k * r, atol=atol, rtol=rtol):
            return f"off by a constant factor {k:.4g}"
    return "the value is off"


def _check_code(ex: Exercise, fn) -> str | None:
    if not callable(fn):
        return f"expected a function {ex.signature}, got {_describe(fn)}"
    ref_fn = ex.solution()
    try:
        inspect.signature(fn).bind(*ex.cases(np.random.default_rng(0)))
    except TypeError as exc:
        return f"the function must be callable as {ex.signature} ({exc})"
    except ValueError:  # builtins without a signature
        pass
    rng = np.random.default_rng(12345)
    for _ in range(ex.n_cases):
        args = ex.cases(rng)
        want = ref_fn(*args)
        try:
            got = fn(*args)
        except NotImplementedError:
            return "the function is still the blank (it raises NotImplementedError)"
        except Exception as exc:  # the reader's code: report what it raised, where
            return f"for the input {_show_args(args)} your function raised {type(exc).__name__}: {exc}"
        if got is None:
            return "your function returned None (is the body still the blank, or a return missing?)"
        off = _compare(got, want, ex.atol, ex.rtol)
        if off is not None:
            return f"for the input {_show_args(args)}: {off} (expected {_fmt(want)}, got {_fmt(got)})"
    return None


def _fmt(v) -> str:
    try:
        return np.array2string(np.asarray(v, dtype=float), precision=5, suppress_small=True, separator=", ")
    except (TypeError, ValueError):
        return repr(v)[:60]


def _show_args(args: tuple) -> str:
    return "(" + ", ".join(_fmt(a) if not hasattr(a, "__dataclass_fields__") else type(a).__name__ for a in args) + ")"


def verdict(ex_id: str, answer) -> str | None:
    """What is off in ``answer`` to exercise ``ex_id``, or ``None`` if it is right (no printing).

    Parameters
    ----------
    ex_id : str
    answer : object

    Examples
    --------
    >>> verdict("1.1", solution("1.1")) is None
    True
    >>> verdict("1.1", "forty")
    "expected an array of shape (2,) (a list or numpy array), got the string 'forty'"
    """
    ex = _get(ex_id)
    if ex.is_code:
        return _check_code(ex, answer)
    return _compare(answer, ex.solution(), ex.atol, ex.rtol)


def check(ex_id: str, answer, *, quiet: bool = False) -> bool:
    """Check ``answer`` to exercise ``ex_id``; prints a verdict and returns whether it is right.

    Parameters
    ----------
    ex_id : str
        The exercise, e.g. ``"1.2"``.
    answer : object
        The reader's answer: a number, array, bool or str as the exercise asks, or a
        function for a code exercise.
    quiet : bool
        Do not print the verdict.

    Examples
    --------
    >>> check("1.1", solution("1.1"))
    Exercise 1.1 (gravity torques at q = (45, 0) deg): correct.
    True
    >>> check("1.1", None)
    Exercise 1.1 (gravity torques at q = (45, 0) deg): not yet: expected an array of shape (2,) (a list or numpy array), got None.
    False
    """
    ex = _get(ex_id)
    off = verdict(ex_id, answer)
    if not quiet:
        if off is None:
            print(f"Exercise {ex.id} ({ex.title}): correct.")
        else:
            hint = f" Hint: {ex.hint}" if ex.hint and answer is not None else ""
            print(f"Exercise {ex.id} ({ex.title}): not yet: {off}.{hint}")
    return off is None
