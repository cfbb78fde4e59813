"""Measuring responses: step-response metrics and the growth and period of an oscillation (Chapter 2).

It needs nothing but numbers: :mod:`twolink.batch` runs the Ziegler-Nichols experiment and measures it with these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError

__all__ = ["StepMetrics", "step_metrics", "oscillation_growth", "oscillation_period", "find_ultimate_gain"]

# --------------------------------------------------------------------------------------------
# step-response metrics
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of a step response from ``y0`` to ``target`` (all times from the step, in s).

    Attributes
    ----------
    rise_time : float
        Time from 10 % to 90 % of the step (``nan`` if 90 % is never reached).
    overshoot : float
        Peak beyond the target, in percent of the step (0 if none).
    settling_2, settling_5 : float
        Time after which the response stays within 2 % / 5 % of the step around the target
        (``nan`` if it never settles within the record).
    steady_state_error : float
        ``target - y`` averaged over the last 10 % of the record (same unit as ``y``).
    step : float
        ``target - y0``.

    Examples
    --------
    >>> t = np.linspace(0, 1, 1001)
    >>> m = step_metrics(t, 1 - np.exp(-t / 0.05), target=1.0)
    >>> round(m.overshoot, 1), m.step
    (0.0, 1.0)
    """

    rise_time: float
    overshoot: float
    settling_2: float
    settling_5: float
    steady_state_error: float
    step: float

    def summary(self, unit: str = "deg", scale: float = 1.0) -> str:
        """One line of text: the numbers a reader compares (``scale`` converts ``y`` to ``unit``).

        Examples
        --------
        >>> StepMetrics(0.004, 1.25, 0.03, 0.02, 0.0, 1.0).summary()
        'rise 0.004 s, overshoot 1.2 %, settling 2 % 0.030 s / 5 % 0.020 s, steady-state error +0.0000 deg'
        """

        def fmt(v):
            return "never" if not math.isfinite(v) else f"{v:.3f} s"

        return (
            f"rise {fmt(self.rise_time)}, overshoot {self.overshoot:.1f} %, settling 2 % {fmt(self.settling_2)} / "
            f"5 % {fmt(self.settling_5)}, steady-state error {self.steady_state_error * scale:+.4f} {unit}"
        )


def _settling(t, err, band) -> float:
    outside = np.flatnonzero(np.abs(err) > band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return float("nan")
    return float(t[outside[-1] + 1])


def step_metrics(t, y, target: float, y0: float | None = None, t_step: float = 0.0) -> StepMetrics:
    """Rise time, overshoot, settling times (2 %, 5 %) and steady-state error of a step response.

    Parameters
    ----------
    t : (N,) array
        Sample times (s), increasing.
    y : (N,) array
        The response.
    target : float
        The commanded final value.
    y0 : float, optional
        The value before the step (default ``y`` at ``t_step``).
    t_step : float
        When the step was commanded; times are measured from it.

    Examples
    --------
    A first-order response with time constant 0.1 s settles to 2 % in ``0.1 ln 50 = 0.391`` s:

    >>> t = np.linspace(0, 2, 20001)
    >>> m = step_metrics(t, 1 - np.exp(-t / 0.1), target=1.0)
    >>> round(m.rise_time, 4), m.overshoot, round(m.settling_2, 3), round(m.settling_5, 3)
    (0.2197, 0.0, 0.391, 0.3)
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 3:
        raise ParameterError(f"t and y must be 1-D arrays of the same length >= 3, got shapes {t.shape} and {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y)) and math.isfinite(target)):
        raise ParameterError("t, y and target must be finite (a diverged run has no step metrics)")
    keep = t >= t_step - 1e-12
    t, y = t[keep] - t_step, y[keep]
    y0 = float(y[0]) if y0 is None else float(y0)
    step = float(target) - y0
    if step == 0.0:
        raise ParameterError("the step is zero (target == y0): no step response to measure")
    frac = (y - y0) / step  # 0 before, 1 at the target
    i10, i90 = np.flatnonzero(frac >= 0.1), np.flatnonzero(frac >= 0.9)
    rise = float(t[i90[0]] - t[i10[0]]) if i90.size else float("nan")
    overshoot = max(0.0, float(frac.max() - 1.0) * 100.0)
    err = 1.0 - frac
    tail = max(1, t.size // 10)
    return StepMetrics(rise, overshoot, _settling(t, err, 0.02), _settling(t, err, 0.05), float(target - y[-tail:].mean()), step)


# --------------------------------------------------------------------------------------------
# finding Ku and Tu from simulated responses
# --------------------------------------------------------------------------------------------


def _detrend(t, x):
    if t.size < 3:
        return x - x.mean()
    A = np.stack([np.ones_like(t), t - t.mean()], axis=1)
    coef, *_ = np.linalg.lstsq(A, x, rcond=None)
    return x - A @ coef


def oscillation_growth(t, x, t_start: float = 0.0) -> float:
    """Growth rate (1/s) of the oscillation in ``x``: > 0 growing, < 0 decaying, ~0 sustained.

    ``x`` after ``t_start`` is split into two halves; each is detrended (a straight line removed,
    so a slow drift is not mistaken for an oscillation) and the log-ratio of their RMS values is
    divided by the time between the halves' centres. A non-finite sample (a diverged run) counts
    as growing without bound (``inf``).

    Parameters
    ----------
    t : (N,) array
        Sample times (s).
    x : (N,) array
        The oscillating signal (e.g. a joint velocity).
    t_start : float
        Ignore samples before this time (s), e.g. the initial transient.

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> round(oscillation_growth(t, np.exp(-3 * t) * np.sin(60 * t)), 1)
    -3.0
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if t.shape != x.shape or t.ndim != 1:
        raise ParameterError(f"t and x must be 1-D of equal length, got {t.shape} and {x.shape}")
    if not np.all(np.isfinite(x)):
        return math.inf
    keep = t >= t_start
    t, x = t[keep], x[keep]
    if t.size < 8:
        raise ParameterError(f"need at least 8 samples after t_start = {t_start} s, got {t.size}")
    h = t.size // 2
    r1 = math.sqrt(np.mean(_detrend(t[:h], x[:h]) ** 2))
    r2 = math.sqrt(np.mean(_detrend(t[h:], x[h:]) ** 2))
    floor = 1e-13 * max(1.0, float(np.abs(x).max()))
    return float(math.log(max(r2, floor) / max(r1, floor)) / (t[h:].mean() - t[:h].mean()))


def oscillation_period(t, x, t_start: float = 0.0) -> float:
    """Period (s) of the oscillation in ``x`` from the spacing of its zero crossings (after detrending).

    Returns ``nan`` when there are fewer than three crossings.

    Parameters
    ----------
    t : (N,) array
        Sample times (s).
    x : (N,) array
        The oscillating signal.
    t_start : float
        Ignore samples before this time (s).

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> round(oscillation_period(t, 0.3 * t + np.sin(2 * np.pi * t / 0.02)), 4)
    0.02
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    keep = t >= t_start
    t, x = t[keep], x[keep]
    d = _detrend(t, x)
    if not np.any(np.abs(d) > 1e-9 * max(1e-300, float(np.abs(x).max()))):
        return float("nan")  # nothing but a straight line: no oscillation
    s = np.signbit(d)
    i = np.flatnonzero(s[1:] != s[:-1])
    if i.size < 3:
        return float("nan")
    tc = t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i])
    return float(2.0 * np.mean(np.diff(tc)))


def find_ultimate_gain(gains, growth) -> float:
    """The smallest gain where ``growth`` crosses from <= 0 to > 0 (linear interpolation), or ``nan``.

    Parameters
    ----------
    gains : (n,) array_like
        Strictly increasing gains.
    growth : (n,) array_like
        Oscillation growth rate at each gain (:func:`oscillation_growth`); ``inf`` for a diverged run.

    Examples
    --------
    >>> find_ultimate_gain([100, 200, 300, 400], [-5.0, -1.0, 1.0, 3.0])
    250.0
    """
    k, g = np.asarray(gains, dtype=float), np.asarray(growth, dtype=float)
    if k.ndim != 1 or k.shape != g.shape or np.any(np.diff(k) <= 0):
        raise ParameterError("gains must be strictly increasing and match growth in length")
    up = np.flatnonzero((g[:-1] <= 0) & (g[1:] > 0))
    if up.size == 0:
        return float("nan")
    i = up[0]
    if not math.isfinite(g[i + 1]):
        return float(k[i + 1])
    return float(k[i] + (k[i + 1] - k[i]) * (0.0 - g[i]) / (g[i + 1] - g[i]))
