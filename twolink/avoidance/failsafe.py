"""The fail-safes: a layer around every strategy that stops the arm before it touches what it has seen.

Each robot period, before the strategy is asked, :meth:`FailsafeLayer.check` checks

* the reading: stop when ``d`` drops below ``d_stop`` (the report's 5 mm) plus the distance the
  end-effector covers in ``brake_time`` at its current speed (the arm needs a few tens of ms to
  brake);
* the links (the report watched only the end-effector): stop when either link comes within
  ``link_margin`` (plus the braking distance) of the working obstacle estimate
  (:class:`~twolink.avoidance.estimate.Estimate`).

A stop holds the arm where it is (zero velocity reference; the joint PID holds it) to the end.

After the strategy has answered, :meth:`FailsafeLayer.limit` bounds the task velocity the arm is
commanded: a command faster than ``max_speed`` is scaled down to that speed (same direction), so
no answer of a strategy (nor a far-away :class:`~twolink.avoidance.protocol.NewReference`) can
make the joint loop diverge; the result counts those periods (``clamped``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..geometry import Circle
from ..kinematics import joint_positions
from ..params import RobotParams

__all__ = ["FailsafeOptions", "FailsafeLayer", "arm_clearance_at", "arm_clearances"]


@dataclass(frozen=True)
class FailsafeOptions:
    """The fail-safe layer's thresholds.

    Parameters
    ----------
    d_stop : float
        Reading below which the arm stops (m); the report's 5 mm.
    brake_time : float
        Braking allowance (s): the stop distance grows by speed times this (0: the report's rule).
    link_margin : float
        Distance (m) either link keeps from the obstacle estimate.
    links : bool
        Watch the links (False: the report's end-effector-only fail-safe).
    max_speed : float
        Fastest end-effector velocity (m/s) the arm is commanded: a faster command of the
        strategy (or of the task-space PI on its new reference) is scaled down to this speed, in
        the same direction. The default, 2 m/s, is about five times the nominal path's top speed and
        more than twice the fastest command of the built-in strategies in the book's runs
        (0.88 m/s; Chapter 5's potential field: 1.44 m/s), so it changes none of them.

    Examples
    --------
    >>> FailsafeOptions().d_stop, FailsafeOptions(brake_time=0.0, links=False).links
    (0.005, False)
    >>> FailsafeOptions().max_speed
    2.0
    """

    d_stop: float = 0.005
    brake_time: float = 0.06
    link_margin: float = 0.01
    links: bool = True
    max_speed: float = 2.0

    def __post_init__(self) -> None:
        for name in ("d_stop", "brake_time", "link_margin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"FailsafeOptions.{name} must be a finite number >= 0, got {v!r}")
        v = self.max_speed
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
            raise ParameterError(f"FailsafeOptions.max_speed must be a finite speed > 0 (m/s), got {v!r}")


def _seg_dist(px, py, ax, ay, bx, by) -> float:
    ux, uy = bx - ax, by - ay
    t = ((px - ax) * ux + (py - ay) * uy) / (ux * ux + uy * uy)
    t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
    return math.hypot(px - ax - t * ux, py - ay - t * uy)


def arm_clearance_at(elbow, tip, circle: Circle) -> float:
    """Clearance (m) of both links (base-elbow, elbow-tip) to ``circle``, on plain floats.

    The scalar form of :func:`twolink.geometry.arm_clearance` for one pose, for per-period loops.

    Parameters
    ----------
    elbow, tip : pair of float
        Elbow and end-effector positions (m).
    circle : Circle

    Examples
    --------
    >>> round(arm_clearance_at((1.0, 0.0), (1.6, 0.0), Circle(1.3, 0.3, 0.1)), 12)
    0.2
    """
    (ex, ey), (x, y), cx, cy = elbow, tip, circle.x, circle.y
    return min(_seg_dist(cx, cy, 0.0, 0.0, ex, ey), _seg_dist(cx, cy, ex, ey, x, y)) - circle.r


def arm_clearances(q, circle: Circle, p: RobotParams) -> np.ndarray:
    """:func:`twolink.geometry.arm_clearance` (the smallest over both links) of many poses, in fewer array passes.

    The same arithmetic element by element, so the same numbers; for the planner's and the
    runner's checks of whole paths.

    Parameters
    ----------
    q : array_like, shape (..., 2)
    circle : Circle
    p : RobotParams

    Examples
    --------
    >>> from twolink.geometry import arm_clearance
    >>> q, c = np.array([[0.0, 0.0], [0.3, 1.2]]), Circle(1.0, 0.5, 0.2)
    >>> bool(np.array_equal(arm_clearances(q, c, RobotParams()), arm_clearance(q, c, RobotParams())))
    True
    """
    pts = joint_positions(q, p)
    ex, ey, tx, ty = pts[..., 1, 0], pts[..., 1, 1], pts[..., 2, 0], pts[..., 2, 1]
    cx, cy = circle.x, circle.y
    n2 = ex * ex + ey * ey  # link 1, from the base (0, 0) to the elbow
    s = np.minimum(np.maximum((cx * ex + cy * ey) / np.where(n2 > 0, n2, 1.0), 0.0), 1.0)  # np.clip, without its wrapper
    d1 = np.hypot(cx - s * ex, cy - s * ey)
    ux, uy = tx - ex, ty - ey  # link 2
    n2 = ux * ux + uy * uy
    s = np.minimum(np.maximum(((cx - ex) * ux + (cy - ey) * uy) / np.where(n2 > 0, n2, 1.0), 0.0), 1.0)
    d2 = np.hypot(cx - (ex + s * ux), cy - (ey + s * uy))
    return np.minimum(d1 - circle.r, d2 - circle.r)


class FailsafeLayer:
    """The fail-safe layer of one run: :meth:`check` every robot period, before the strategy is asked.

    The link check fires only while the link is closing in on the estimate (its clearance to the
    current estimate is smaller than at the previous pose): an arm at rest, or moving away, next to
    a pessimistic estimate is in no danger.

    Parameters
    ----------
    options : FailsafeOptions

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> layer = FailsafeLayer(FailsafeOptions(brake_time=0.0))
    >>> layer.check(SimpleNamespace(d=0.004, speed=0.0, estimate=None, elbow=(1.0, 0.0), x=1.6, y=0.0))
    'd < 5 mm'
    """

    def __init__(self, options: FailsafeOptions):
        if not isinstance(options, FailsafeOptions):
            raise ParameterError(f"options must be a FailsafeOptions, got {type(options).__name__}")
        self.options = options
        self._prev = None

    def check(self, obs) -> str | None:
        """Why the fail-safes stop the arm now, or None.

        Parameters
        ----------
        obs : Observation
        """
        o = self.options
        brake = o.brake_time * obs.speed
        prev, self._prev = self._prev, (obs.elbow, (obs.x, obs.y))
        if obs.d is not None and obs.d < o.d_stop + brake:
            return f"d < {o.d_stop * 1000:g} mm" + (" + braking distance" if o.brake_time > 0 else "")
        est = None if obs.estimate is None else obs.estimate.circle
        if not o.links or est is None:
            return None
        clr = arm_clearance_at(obs.elbow, (obs.x, obs.y), est)
        if clr >= o.link_margin + brake:
            return None
        closing = prev is not None and clr < arm_clearance_at(*prev, est) - 1e-9
        return "link clearance" if closing else None

    def limit(self, vx: float, vy: float) -> tuple[float, float, bool]:
        """The commanded task velocity bounded to ``max_speed``: ``(vx, vy, clamped)``.

        A command no faster than ``max_speed`` comes back unchanged (the same floats); a faster
        one is scaled down to ``max_speed`` in the same direction.

        Parameters
        ----------
        vx, vy : float
            The command (m/s), finite.

        Examples
        --------
        >>> layer = FailsafeLayer(FailsafeOptions(max_speed=2.0))
        >>> layer.limit(0.3, -0.4)
        (0.3, -0.4, False)
        >>> layer.limit(1e6, 0.0)
        (2.0, 0.0, True)
        """
        m = self.options.max_speed
        if math.hypot(vx, vy) <= m:
            return vx, vy, False
        a = max(abs(vx), abs(vy))  # scale first: hypot of two huge floats overflows
        ux, uy = vx / a, vy / a
        s = math.hypot(ux, uy)
        return m * ux / s, m * uy / s, True
