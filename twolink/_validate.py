"""Small input checks shared by the public functions, and the rule of the two clocks (:func:`steps_per_period`)."""

from __future__ import annotations

import difflib
import math

import numpy as np

from .errors import ContractError, ParameterError, ShapeError
from .params import RobotParams

DEFAULT_PARAMS = RobotParams()


def params_or_default(p: RobotParams | None) -> RobotParams:
    if p is None:
        return DEFAULT_PARAMS
    if not isinstance(p, RobotParams):
        raise ShapeError(f"params must be a twolink.RobotParams, got {type(p).__name__}")
    return p


def pair_array(value, name: str) -> np.ndarray:
    """Return ``value`` as a float array whose last axis has length 2, all finite."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be numeric with last axis of length 2, got {value!r}") from None
    if a.ndim == 0 or a.shape[-1] != 2:
        raise ShapeError(f"{name} must have a last axis of length 2 (joint 1, joint 2), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name} must be finite, got {a!r}")
    return a


def finite_array(value, name: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be numeric, got {value!r}") from None
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name} must be finite, got {a!r}")
    return a


def positive_time(value, name: str) -> None:
    """Refuse a duration or period (s) that is not a finite number > 0."""
    if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be a finite time > 0 s, got {value!r}")


def steps_per_period(dt: float, hold: float) -> int:
    """Number of controller steps in one robot period; ``hold`` must be a whole multiple of ``dt``.

    Parameters
    ----------
    dt : float
        Controller period (s).
    hold : float
        Robot period (s).

    Examples
    --------
    >>> steps_per_period(1e-3, 1e-2), steps_per_period(2e-3, 1e-2)
    (10, 5)
    >>> steps_per_period(3e-3, 1e-2)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: hold (0.01 s) must be a whole multiple of dt (0.003 s)
    """
    positive_time(dt, "dt")
    positive_time(hold, "hold")
    n = round(hold / dt)
    if n < 1 or abs(n * dt - hold) > 1e-9 * hold:
        raise ParameterError(f"hold ({hold:g} s) must be a whole multiple of dt ({dt:g} s)")
    return int(n)


_PAIR_WORDS = {"joint": ("(joint 1, joint 2)", "for each joint"), "axis": ("(x axis, y axis)", "on each axis")}


def nonneg_pair(value, name: str, per: str = "joint") -> tuple[float, float]:
    """A gain or inertia given as one number or a pair (per joint, or per task axis), as two finite floats >= 0.

    Examples
    --------
    >>> nonneg_pair(2, "Kp"), nonneg_pair((1, 0.5), "Kp", per="axis")
    ((2.0, 2.0), (1.0, 0.5))
    >>> nonneg_pair(-1, "Ki", per="axis")
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: Ki must be finite and >= 0 on each axis, got -1
    """
    pair, each = _PAIR_WORDS[per]
    try:
        a = tuple(float(v) for v in np.broadcast_to(np.asarray(value, dtype=float), (2,)))
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number or a pair {pair}, got {value!r}") from None
    if not all(math.isfinite(v) and v >= 0 for v in a):
        raise ParameterError(f"{name} must be finite and >= 0 {each}, got {value!r}")
    return a


def conform(
    obj, role: str, required: tuple[str, ...], optional: tuple[str, ...] = (), attributes: tuple[str, ...] = ()
) -> frozenset[str]:
    """Check ``obj`` once, up front, against an extension point's declared members.

    Every name in ``required`` must be a callable member of ``obj``. A public member whose name is
    close to a declared one but not equal (``joint_barier`` for ``joint_barrier``) is refused, so
    that a misspelt optional member is never silently ignored. ``attributes`` are declared data
    members (any value, e.g. a name or a rate), checked for misspellings like the methods.
    Returns the optional members and attributes ``obj`` has: the caller decides once which to
    use, and never probes the object again.

    Examples
    --------
    >>> class Strategy:
    ...     def command(self, obs): ...
    ...     def joint_barier(self, t): ...
    >>> conform(Strategy(), "strategy", ("command",), ("reset", "joint_barrier"))
    Traceback (most recent call last):
    ...
    twolink.errors.ContractError: strategy Strategy has a member 'joint_barier': did you mean 'joint_barrier'? \
(declared members: command, reset, joint_barrier)
    """
    methods = tuple(required) + tuple(optional)
    declared = methods + tuple(attributes)
    what = f"{role} {type(obj).__name__}"
    listing = f"(declared members: {', '.join(declared)})"
    members = {name for name in dir(obj) if not name.startswith("_")}
    for name in sorted(members - set(declared)):
        close = difflib.get_close_matches(name, [d for d in declared if d not in members], n=1, cutoff=0.8)
        if close:
            raise ContractError(f"{what} has a member {name!r}: did you mean {close[0]!r}? {listing}")
    for name in methods:
        if name in members and not callable(getattr(obj, name)):
            raise ContractError(f"{what}: member {name!r} must be a method, got {type(getattr(obj, name)).__name__} {listing}")
    missing = [name for name in required if name not in members]
    if missing:
        raise ContractError(f"{what} lacks the required member(s) {', '.join(map(repr, missing))} {listing}")
    return frozenset(name for name in (*optional, *attributes) if name in members)


def time_span(reference) -> tuple[float, float | None]:
    """A reference's declared start and end times (s), read once: ``t_start`` (0 when it has none), ``t_end`` (None).

    A reference is anything :func:`twolink.sim.sample_reference` can sample; ``t_start`` and
    ``t_end`` are its two optional data members (:func:`conform` refuses a misspelt one).

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> time_span(TRAJECTORY_A), time_span(lambda t: t)
    ((0.0, 5.0), (0.0, None))
    """
    has = conform(reference, "reference", (), attributes=("t_start", "t_end"))
    return float(reference.t_start) if "t_start" in has else 0.0, float(reference.t_end) if "t_end" in has else None


# --- added by avoidance core: the options' field checks


def check_fields(options, names: tuple[str, ...], *, positive: bool = False, finite: bool = True, unit: str = "") -> None:
    """Refuse a field of ``options`` that is not a number >= 0 (``positive``: > 0), finite unless ``finite=False``.

    The error names the class and the field, says what is allowed and shows the value.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> check_fields(SimpleNamespace(hold=0.0), ("hold",), positive=True, unit="s")
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: SimpleNamespace.hold must be a finite number > 0 s, got 0.0
    """
    for name in names:
        v = getattr(options, name)
        number = isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v)
        if not (number and (math.isfinite(v) or not finite) and (v > 0 if positive else v >= 0)):
            what = f"{'finite ' if finite else ''}number {'>' if positive else '>='} 0{' ' + unit if unit else ''}"
            raise ParameterError(f"{type(options).__name__.lstrip('_')}.{name} must be a {what}, got {v!r}")
