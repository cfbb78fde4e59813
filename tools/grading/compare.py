"""The grader's comparison of a student's result with the expected one, and how values are shown.

:func:`mismatch` returns ``None`` when ``got`` matches ``expected`` and otherwise one sentence saying how
it differs. Numbers and arrays match by ``np.allclose(got, expected, atol, rtol)`` with the same shape;
dataclasses (``got`` is a :class:`~grading.codec.Record`) field by field; tuples and lists element by
element; strings and booleans exactly. Everything runs in the grader's process, on decoded data.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from grading.codec import Record


def _numeric(value) -> np.ndarray | None:
    if isinstance(value, bool | np.bool_ | str | Record) or value is None:
        return None
    try:
        a = np.asarray(value)
    except (ValueError, TypeError):
        return None
    return a if a.dtype.kind in "iufcb" and not (a.dtype.kind == "b" and a.ndim == 0) else None


def mismatch(expected, got, atol: float, rtol: float, where: str = "") -> str | None:
    """``None`` if ``got`` matches ``expected``, else what differs (``where`` names the part).

    Examples
    --------
    >>> mismatch(np.eye(2), [[1.0, 0.0], [0.0, 1.0]], 1e-9, 1e-6) is None
    True
    >>> mismatch((1.0, "up"), (1.0, "down"), 1e-9, 1e-6)
    "item 1: expected 'up', got 'down'"
    """
    at = f"{where}: " if where else ""
    if dataclasses.is_dataclass(expected) and not isinstance(expected, type):
        return _dataclass(expected, got, atol, rtol, where)
    if isinstance(expected, bool | np.bool_ | str) or expected is None:
        same = type(got) is type(expected) or isinstance(expected, bool | np.bool_) and isinstance(got, bool)
        return None if same and got == expected else f"{at}expected {show(expected)}, got {show(got)}"
    exp = _numeric(expected)
    if exp is not None:
        return _arrays(exp, got, atol, rtol, at)
    if isinstance(expected, tuple | list):
        if not isinstance(got, tuple | list) or len(got) != len(expected):
            return f"{at}expected {len(expected)} values, got {show(got)}"
        for i, (e, g) in enumerate(zip(expected, got)):
            if (why := mismatch(e, g, atol, rtol, f"{where}item {i}" if not where else f"{where}[{i}]")) is not None:
                return why
        return None
    if isinstance(expected, dict):
        if not isinstance(got, dict) or set(got) != set(expected):
            return f"{at}expected the keys {sorted(map(str, expected))}, got {show(got)}"
        return next(
            (w for k in expected if (w := mismatch(expected[k], got[k], atol, rtol, f"{where}[{k!r}]")) is not None), None
        )
    raise TypeError(f"the hidden test's expected value is a {type(expected).__name__}, which the grader cannot compare")


def _arrays(exp: np.ndarray, got, atol: float, rtol: float, at: str) -> str | None:
    g = _numeric(got)
    if g is None:
        return f"{at}expected {show(exp)}, got {show(got)}"
    if g.shape != exp.shape:
        return f"{at}expected shape {exp.shape}, got shape {g.shape}: {show(got)}"
    if exp.dtype.kind == "b" or g.dtype.kind == "b":
        return None if np.array_equal(g, exp) else f"{at}expected {show(exp)}, got {show(g)}"
    if np.allclose(g, exp, atol=atol, rtol=rtol, equal_nan=True):
        return None
    err = np.abs(g.astype(complex) - exp.astype(complex))
    worst = np.unravel_index(int(np.nanargmax(np.where(np.isnan(err), np.inf, err))), exp.shape) if exp.ndim else ()
    pos = f" (largest error {float(err[worst]):.3g} at index {tuple(int(i) for i in worst)})" if exp.ndim else ""
    return f"{at}expected {show(exp)}, got {show(g)}{pos}"


def _dataclass(expected, got, atol: float, rtol: float, where: str) -> str | None:
    name = f"{type(expected).__module__}.{type(expected).__qualname__}"
    at = f"{where}: " if where else ""
    if not isinstance(got, Record) or got.type.rsplit(".", 1)[-1] != type(expected).__qualname__:
        return f"{at}expected a {type(expected).__qualname__}, got {show(got)}"
    for f in dataclasses.fields(expected):
        if f.name not in got.fields:
            return f"{at}{name} without the field {f.name}"
        part = f"{where}.{f.name}" if where else f.name
        if (why := mismatch(getattr(expected, f.name), got.fields[f.name], atol, rtol, part)) is not None:
            return why
    return None


def show(value, limit: int = 400) -> str:
    """A short text of a value for the feedback page (arrays to 6 significant digits)."""
    if isinstance(value, np.ndarray):
        text = np.array2string(value, precision=6, threshold=20, max_line_width=100)
    elif isinstance(value, Record):
        text = f"{value.type.rsplit('.', 1)[-1]}(" + ", ".join(f"{k}={show(v, 80)}" for k, v in value.fields.items()) + ")"
    elif isinstance(value, tuple | list):
        inner = ", ".join(show(v, 120) for v in value)
        text = f"({inner}{',' if len(value) == 1 else ''})" if isinstance(value, tuple) else f"[{inner}]"
    elif isinstance(value, float):
        text = f"{value:.6g}"
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
