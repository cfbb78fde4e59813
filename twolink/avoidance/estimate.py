"""The obstacle estimate: a circle fit of the mapped points, accepted only when they span enough arc.

Two circles come out of the map every robot period:

* the **accepted fit** (:attr:`Estimate.fit`): a fit of all mapped points, accepted once at
  least ``min_points`` readings span ``min_arc`` of reading directions (or the reading is closer
  than ``d_decide`` and a decision is due), with a small residual and small standard errors, and
  (optionally) a centre that lies ahead of the points along their reading directions. It is
  dropped again when new points disagree with it (``refit``).
* the **working estimate** (:attr:`Estimate.circle`), the one the fail-safes watch: the accepted
  fit inflated by two standard errors (at most 0.1 m), unless it was accepted only because a
  decision was due (then it is not trusted for safety); before it, the *largest* obstacle the
  readings allow: tangent to the last reading at its mapped point, of
  radius at most ``r_assumed``, and no larger than the free discs of all earlier readings allow
  (no obstacle point lies closer to a past end-effector position than its reading said).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._circles import arc_span
from .._core import njit
from .._validate import check_fields, whole_number
from ..errors import DegenerateFitError
from ..geometry import Circle, CircleFit, fit_circle
from .sensor import ObstacleMap, Sensor

__all__ = ["EstimateOptions", "Estimate", "Estimator"]


@dataclass(frozen=True)
class EstimateOptions:
    """How the map becomes an obstacle estimate.

    Parameters
    ----------
    fit_method : str
        Fit of the accepted estimate (:func:`twolink.geometry.fit_circle`; ``"kasa"`` is the report's).
    min_points : int
        Points needed before a fit is tried.
    min_arc : float
        Arc of reading directions (rad) the points must span (0: the report's, no check).
    fit_tol : float
        Largest RMS residual (m) of an accepted fit, plus three times the sensor noise.
    sigma_max : float
        Largest sum of the fit's standard errors (radius plus centre, m); ``inf``: no check.
    d_decide : float
        Below this reading (m) a decision is due: the arc and standard-error checks are waived.
    consistency : bool
        Require the fitted centre to lie ahead of the points along their reading directions.
    refit : bool
        Drop the accepted fit when the last 10 points disagree with it (the report decided once).
    r_assumed : float
        Largest obstacle radius assumed before any fit (m).
    fit_every : int
        A fit is tried every ``fit_every`` robot periods (1: as soon as ``min_points`` are mapped, as
        the report's code fits its 49 points, ``if (n==50)`` in ``Task5_main.m``).

    Examples
    --------
    >>> EstimateOptions().fit_method, EstimateOptions(fit_method="kasa", min_arc=0.0).min_arc
    ('geometric', 0.0)
    """

    fit_method: str = "geometric"
    min_points: int = 10
    min_arc: float = math.radians(15.0)
    fit_tol: float = 0.002
    sigma_max: float = 0.01
    d_decide: float = 0.12
    consistency: bool = True
    refit: bool = True
    r_assumed: float = 0.2
    fit_every: int = 4

    def __post_init__(self) -> None:
        check_fields(self, ("min_arc", "fit_tol", "sigma_max", "d_decide", "r_assumed"), finite=False)
        whole_number(self.min_points, "EstimateOptions.min_points", 3)
        whole_number(self.fit_every, "EstimateOptions.fit_every", 1)


@dataclass(frozen=True)
class Estimate:
    """What is known of the obstacle at one instant.

    Attributes
    ----------
    circle : Circle or None
        The working estimate the fail-safes watch (None before the first reading).
    fit : CircleFit or None
        The accepted fit, if any.
    t_fit : float or None
        When the accepted fit was accepted (s).
    accepted : int
        How many fits have been accepted so far (more than one after a refit).

    Examples
    --------
    >>> Estimate(None, None, None, 0).circle is None
    True
    """

    circle: Circle | None
    fit: CircleFit | None
    t_fit: float | None
    accepted: int


def _consistent(c: Circle, pts: np.ndarray, normals: np.ndarray, max_angle: float = math.radians(25.0)) -> bool:
    """Does the centre lie ahead of (at least 90 % of) the points along their reading directions?"""
    v = c.center - pts
    dist = np.hypot(v[:, 0], v[:, 1])
    cosang = (v * normals).sum(axis=1) / np.where(dist > 0, dist, 1.0)
    return bool(np.mean(cosang >= math.cos(max_angle)) >= 0.9)


def _largest_consistent_disc(point, normal, free, r_max: float, slack: float = 0.0) -> Circle:
    r"""The largest disc tangent at ``point`` (centre ahead along ``normal``) that no free disc overlaps.

    A free disc (centre P, radius b) holds no obstacle point. The disc of radius r centred at
    :math:`N + r\mathbf n` keeps out of it while :math:`|N + r\mathbf n - P| \ge r + b`, i.e. for
    :math:`r \le (|w|^2 - b^2) / (2 (b - \mathbf n \cdot w))` with :math:`w = N - P` (when
    :math:`b > \mathbf n \cdot w`; otherwise that disc sets no bound).

    Parameters
    ----------
    point, normal : pair of float
        The mapped point N and its reading direction (unit).
    free : sequence of (x, y, b)
        Free discs.
    r_max : float
        Upper bound of the radius (m).
    slack : float
        Shrink every free disc by this much (m), e.g. three noise standard deviations.

    Examples
    --------
    >>> _largest_consistent_disc((1.0, 0.0), (1.0, 0.0), [], 0.2).r
    0.2
    >>> round(_largest_consistent_disc((1.0, 0.0), (1.0, 0.0), [(1.2, 0.3, 0.2)], 0.2).r, 4)
    0.1125
    """
    N0, N1 = float(point[0]), float(point[1])
    n0, n1 = float(normal[0]), float(normal[1])
    r = float(r_max)
    if len(free):
        F = free if type(free) is np.ndarray and free.ndim == 2 and free.dtype == float else np.asarray(free, dtype=float)
        r = float(_disc_bound(N0, N1, n0, n1, F.reshape(-1, 3), r, float(slack)))
    r = max(r, 1e-4)
    return Circle(N0 + r * n0, N1 + r * n1, r)


@njit(cache=True, nogil=True)
def _disc_bound(N0, N1, n0, n1, F, r, slack):
    """``min(r, (|w|^2 - b^2) / (2 (b - n.w)))`` over the free discs (rows of ``F``) that set a bound."""
    for i in range(F.shape[0]):
        b = max(F[i, 2] - slack, 0.0)
        w0, w1 = N0 - F[i, 0], N1 - F[i, 1]
        den = b - (w0 * n0 + w1 * n1)
        if den > 1e-12:
            v = (w0 * w0 + w1 * w1 - b * b) / (2 * den)
            if v < r:
                r = v
    return r


class Estimator:
    """Keeps the :class:`Estimate` up to date as readings come in (one :meth:`update` per robot period).

    Parameters
    ----------
    options : EstimateOptions
    noise : float
        The sensor's noise standard deviation (m), known to the robot.

    Examples
    --------
    >>> m, est = ObstacleMap(), Estimator(EstimateOptions())
    >>> m.add(1.0, 0.3, 0.2, -np.pi / 2)
    >>> est.update(0, 0.0, m, 0.2).circle.r  # one reading: the largest disc it allows
    0.2
    """

    def __init__(self, options: EstimateOptions, noise: float = 0.0):
        self.o, self.noise = options, float(noise)
        self.tol = options.fit_tol + 3 * self.noise  # largest RMS residual (m) accepted with this noise
        self.fit: CircleFit | None = None
        self.t_fit: float | None = None
        self.accepted = 0
        self._decided = False
        self._circle: Circle | None = None
        self._forced = False  # the accepted fit was taken because a decision was due, not because it is well posed
        self._inflated: tuple = (None, None)  # (fit, its inflated circle): made once per accepted fit
        self._last: Estimate | None = None

    def update(self, k: int, t: float, m: ObstacleMap, d: float) -> Estimate:
        """Take the map after the reading of robot period ``k`` (time ``t``, reading ``d``).

        Parameters
        ----------
        k : int
        t : float
        m : ObstacleMap
        d : float
            This period's reading (1000: nothing).

        Returns
        -------
        Estimate
        """
        seen = d < Sensor.NO_READING
        if seen and self._decided and self.o.refit and k % 5 == 0 and len(m) >= 10:
            last = m.points[-10:]
            c = self.fit.circle
            e2 = (np.hypot(last[:, 0] - c.x, last[:, 1] - c.y) - c.r) ** 2
            if math.sqrt(e2.sum() / e2.size) > self.tol:  # the RMS residual (np.mean's sum and division)
                self._decided = False
        if seen and not self._decided and len(m) >= self.o.min_points and k % self.o.fit_every == 0:
            self._try_accept(t, m, d)
        if self.fit is not None and not self._forced:
            f = self.fit
            if self._inflated[0] is not f:
                self._inflated = (f, f.circle.inflated(min(2 * (f.sigma_r + f.sigma_center), 0.1)))
            self._circle = self._inflated[1]
        elif seen:
            self._running(m)
        e = self._last
        if e is None or e.circle is not self._circle or e.fit is not self.fit or e.accepted != self.accepted:
            e = self._last = Estimate(self._circle, self.fit, self.t_fit, self.accepted)
        return e

    def _try_accept(self, t: float, m: ObstacleMap, d: float) -> None:
        o = self.o
        due, arc = d < o.d_decide, arc_span(m.normals, (0.0, 0.0))
        if not (arc >= o.min_arc or due):
            return
        try:
            f = fit_circle(m.points, o.fit_method)
        except DegenerateFitError:
            return
        well_posed = arc >= o.min_arc and f.sigma_r + f.sigma_center <= o.sigma_max
        if f.residual > self.tol or not (well_posed or due):
            return
        if o.consistency and not _consistent(f.circle, m.points, m.normals):
            return
        self.fit, self.t_fit, self._decided, self._forced = f, t, True, not well_posed
        self.accepted += 1

    def _running(self, m: ObstacleMap) -> None:
        """The largest disc the readings allow, tangent at the newest mapped point (never too small)."""
        x, y, nx, ny = m.newest()
        self._circle = _largest_consistent_disc((x, y), (nx, ny), m.free[-300::3], self.o.r_assumed, 3 * self.noise + 1e-3)
