"""The fail-safes: a layer around every strategy that stops the arm before it touches what it has seen.

Each robot period, before the strategy is asked, :meth:`FailsafeLayer.check` checks

* the reading: stop when ``d`` drops below ``d_stop`` (the report's 5 mm) plus the distance the
  end-effector covers in ``brake_time`` at its current speed (the arm needs a few tens of ms to
  brake);
* the links (the report watched only the end-effector): stop when either link comes within
  ``link_margin`` (plus the braking distance) of the working obstacle estimate
  (the observation's ``estimate``).

A stop holds the arm where it is (zero velocity reference; the joint PID holds it) to the end.

After the strategy has answered, :meth:`FailsafeLayer.limit` bounds the task velocity the arm is
commanded: a command faster than ``max_speed`` is scaled down to that speed (same direction), so
no answer of a strategy (nor a far-away :class:`~twolink.avoidance.strategy.NewReference`) can
make the joint loop diverge; the result counts those periods (``clamped``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import _core
from .._validate import check_fields, instance_of

__all__ = ["FailsafeOptions", "FailsafeLayer"]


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
        check_fields(self, ("d_stop", "link_margin"), unit="m")
        check_fields(self, ("brake_time",), unit="s")
        check_fields(self, ("max_speed",), positive=True, unit="m/s")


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
        instance_of(options, FailsafeOptions, "options")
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
        prev, self._prev = self._prev, (*obs.elbow, obs.x, obs.y)
        if obs.d is not None and obs.d < o.d_stop + brake:
            return f"d < {o.d_stop * 1000:g} mm" + (" + braking distance" if o.brake_time > 0 else "")
        est = None if obs.estimate is None else obs.estimate.circle
        if not o.links or est is None:
            return None
        clr = min(_core.link_clearances(*obs.elbow, obs.x, obs.y, est.x, est.y, est.r))
        if clr >= o.link_margin + brake:
            return None
        closing = prev is not None and clr < min(_core.link_clearances(*prev, est.x, est.y, est.r)) - 1e-9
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
