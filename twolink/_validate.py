"""Small input checks shared by the public functions, and the rule of the two clocks (:func:`steps_per_period`)."""

from __future__ import annotations

import difflib
import math
import os

import numpy as np

from .errors import ContractError, ParameterError, RunTooLong, ShapeError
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
    a = finite_array(value, name, "numeric with last axis of length 2")
    if a.ndim == 0 or a.shape[-1] != 2:
        raise ShapeError(f"{name} must have a last axis of length 2 (joint 1, joint 2), got shape {a.shape}")
    return a


def finite_array(value, name: str, kind: str = "numeric") -> np.ndarray:
    """Return ``value`` as a float array, all finite; ``kind`` says what it must be, for the message."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be {kind}, got {value!r}") from None
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name} must be finite, got {a!r}")
    return a


def positive_time(value, name: str) -> None:
    """Refuse a duration or period (s) that is not a finite number > 0."""
    if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be a finite time > 0 s, got {value!r}")


def whole_number(value, name: str, least: int, error: type = ParameterError) -> None:
    """Refuse a count that is not an integer >= ``least`` (a bool is not a count), with ``error``.

    Examples
    --------
    >>> whole_number(2, "n", 2)
    >>> whole_number(1.5, "n", 2)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: n must be an integer >= 2, got 1.5
    """
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= least):
        raise error(f"{name} must be an integer >= {least}, got {value!r}")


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


def clock(dt: float, hold: float, rk_substeps=1, joint_limits=False, lock=(False, False)) -> tuple:
    """The joint loop's checked clock and switches, as the kernels take them: ``(n_sub, dt, n_rk, limits, lock1, lock2)``.

    ``n_sub`` is :func:`steps_per_period`, ``n_rk`` the RK4 steps per controller step (an integer >= 1), and
    ``lock`` a pair of bools (a locked joint is held rigidly).

    Examples
    --------
    >>> clock(1e-3, 1e-2, lock=(0, 1))
    (10, 0.001, 1, False, False, True)
    """
    n_sub = steps_per_period(dt, hold)
    whole_number(rk_substeps, "rk_substeps", 1)
    lock = tuple(bool(v) for v in lock)
    if len(lock) != 2:
        raise ParameterError(f"lock must be a pair of bools, got {lock!r}")
    return n_sub, float(dt), int(rk_substeps), bool(joint_limits), *lock


def joint_and_other(joint, other) -> tuple[bool, bool]:
    """Refuse a tested joint that is not 1 or 2, or an other joint that is neither ``"free"`` nor ``"locked"``;
    return the joints' locks ``(lock1, lock2)`` of a run that tests ``joint`` (only a locked other joint is held).

    Examples
    --------
    >>> joint_and_other(1, "locked"), joint_and_other(2, "free")
    ((False, True), (False, False))
    """
    if joint not in (1, 2):
        raise ParameterError(f"joint must be 1 or 2, got {joint!r}")
    if other not in ("free", "locked"):
        raise ParameterError(f"other must be 'free' (the other joint moves) or 'locked' (held rigidly), got {other!r}")
    return (False, other == "locked") if joint == 1 else (other == "locked", False)


#: The machine's physical memory (bytes), read once (8 GB where the system has no ``sysconf``, e.g. Windows).
#: A run (or batch) may keep a quarter of it. A single run needs about 0.25 kB per sample at its peak (it keeps
#: about 0.1 kB: q, qd, tau; and x, y, t and the references while its result is built); a batch keeps 16 B per
#: sample for each output its caller asks for (:func:`twolink.batch._batch_simulate`'s ``keep``).
MEMORY = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 8 * 10**9


def check_samples(samples: int, asked: str, bytes_per_sample: int = 250) -> None:
    """Refuse a run that would keep more than a quarter of the machine's :data:`MEMORY`, before it allocates it.

    ``samples`` is what the run would keep (controller steps, summed over the runs of a batch),
    ``bytes_per_sample`` what it keeps of each, and ``asked`` what was asked, for the message
    (e.g. ``"t_end = 1e+09 s at dt = 0.001 s"``). With 24 GB of memory a single run may keep about
    2.4e7 samples (6.7 hours at the default dt = 1 ms); the book's largest run (Chapter 2's 400-gain
    sweep) has 8e4 samples, its longest single run 1e4.

    Examples
    --------
    >>> check_samples(5001, "t_end = 5 s at dt = 0.001 s")  # fine
    >>> try:
    ...     check_samples(10**12, "t_end = 1e+09 s at dt = 0.001 s")
    ... except RunTooLong as exc:
    ...     print(str(exc).split(";")[0])
    t_end = 1e+09 s at dt = 0.001 s is 1e+12 samples (about 250 TB)
    """
    limit = MEMORY // 4 // int(bytes_per_sample)
    if samples > limit:
        size, memory = _size(samples * bytes_per_sample), _size(MEMORY)
        msg = f"{asked} is {samples:.3g} samples (about {size}); the limit on this machine is {limit:.3g} samples,"
        raise RunTooLong(
            f"{msg} a quarter of its {memory} of memory: shorten the run or lengthen dt", samples=int(samples), limit=limit
        )


def _size(nbytes: float) -> str:
    """``nbytes`` in kB, MB, GB, TB, ... (powers of 1000), two or three significant digits."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if nbytes < 999.5 or unit == "PB":
            return f"{nbytes:.2g} {unit}" if nbytes < 99.5 else f"{nbytes:.0f} {unit}"
        nbytes /= 1000


def sample_reference(reference, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate a reference ``reference(t) -> (position, velocity)`` (vectorised, e.g. a
    :class:`~twolink.trajectory.CubicTrajectory`) on the times ``t`` (n,) and check it: two (n, 2) arrays.

    Used by :func:`twolink.sim.simulate` (joint references) and by the task-space loops (end-effector references).

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> pos, vel = sample_reference(TRAJECTORY_A, np.array([0.0, 5.0]))
    >>> pos.round(6).tolist(), vel.shape
    ([[0.71, 1.08], [1.485, 0.041]], (2, 2))
    """
    if not callable(reference):
        raise ShapeError(
            f"reference must be callable as reference(t) -> (position, velocity), e.g. a CubicTrajectory; got {type(reference).__name__}"
        )
    pos, vel = (pair_array(a, "reference output") for a in reference(t))
    if pos.shape != (t.size, 2) or vel.shape != (t.size, 2):
        raise ShapeError(f"reference(t) must return two arrays of shape {(t.size, 2)}, got {pos.shape} and {vel.shape}")
    return pos, vel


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
    obj, role: str, required: tuple[str, ...], optional: tuple[str, ...] = (), attributes: dict | None = None
) -> frozenset[str]:
    """Check ``obj`` once, up front, against an extension point's declared members.

    Every name in ``required`` must be a callable member of ``obj``. ``attributes`` maps each declared
    data member to the type(s) its value may have (e.g. ``{"t_end": (int, float)}``). A public member
    whose name is close to a declared one that ``obj`` lacks (``joint_barier`` without ``joint_barrier``)
    is refused with "did you mean", so that a misspelt optional member is never silently ignored,
    if it could stand for that member: a callable for a method, a value of the declared type(s) for
    a data member. Any other member is the object's own (a dict ``cases``, a list ``torques``) and
    is left alone. Returns the optional members and attributes ``obj`` has: the caller decides once
    which to use, and never probes the object again.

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

    A member of the object's own, close to a declared name but not of its kind, is accepted:

    >>> class Mine:
    ...     cases = {}
    ...     def command(self, obs): ...
    >>> sorted(conform(Mine(), "strategy", ("command",), ("reset",), {"case": str}))
    []
    """
    attributes = attributes or {}
    methods = tuple(required) + tuple(optional)
    declared = methods + tuple(attributes)
    what = f"{role} {type(obj).__name__}"
    listing = f"(declared members: {', '.join(declared)})"
    members = {name for name in dir(obj) if not name.startswith("_")}

    for name in sorted(members - set(declared)):
        v, near = getattr(obj, name, None), difflib.get_close_matches(name, [d for d in declared if d not in members], 3, 0.8)
        close = [d for d in near if (callable(v) if d in methods else isinstance(v, attributes[d]))]  # it could stand for d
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

    A reference is anything :func:`sample_reference` can sample; ``t_start`` and
    ``t_end`` are its two optional data members (:func:`conform` refuses a misspelt one).

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> time_span(TRAJECTORY_A), time_span(lambda t: t)
    ((0.0, 5.0), (0.0, None))
    """
    has = conform(reference, "reference", (), attributes={"t_start": (int, float, np.number), "t_end": (int, float, np.number)})
    return float(reference.t_start) if "t_start" in has else 0.0, float(reference.t_end) if "t_end" in has else None


# --- the options classes' fields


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
        number = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) and not math.isnan(v)
        if not (number and (math.isfinite(v) or not finite) and (v > 0 if positive else v >= 0)):
            what = f"{'finite ' if finite else ''}number {'>' if positive else '>='} 0{' ' + unit if unit else ''}"
            raise ParameterError(f"{type(options).__name__}.{name} must be a {what}, got {v!r}")


def instance_of(value, cls: type, name: str, hint: str = "") -> None:
    """Refuse ``value`` unless it is a ``cls``, with a :class:`~twolink.errors.ParameterError` naming both (and ``hint``).

    Examples
    --------
    >>> instance_of(0.5, RobotParams, "params")
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: params must be a RobotParams, got float
    """
    if not isinstance(value, cls):
        raise ParameterError(f"{name} must be a {cls.__name__}{hint}, got {type(value).__name__}")


def options_or_default(options, cls):
    """``cls()`` for None, ``options`` if it is a ``cls``, else a :class:`~twolink.errors.ParameterError` naming both.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> Options = dataclass(frozen=True)(type("Options", (), {}))
    >>> options_or_default(None, Options) == Options()
    True
    >>> options_or_default(0.5, Options)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: options must be a Options, got float
    """
    if options is None:
        return cls()
    instance_of(options, cls, "options")
    return options
