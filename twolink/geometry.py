r"""Plane geometry of Chapter 5: circles, circle fits, tangents, via points.

Everything here is pure geometry (no simulation); :mod:`twolink.avoidance` builds the sensing
and avoidance protocol on top of it. The angular span of points and the arm's clearance from a
circle, which only the package reads, are in ``_circles``.

Circle fits (all return a ``CircleFit``, the fit and its uncertainty):

* ``"kasa"`` (Kåsa 1976; the report's ``circfit``): linear least squares on
  :math:`x^2 + y^2 + D x + E y + F = 0`. Cheap, exact on exact data, but biased toward too-small
  circles when noisy points cover a short arc.
* ``"pratt"``, ``"taubin"``, ``"hyper"`` (Pratt 1987, Taubin 1991, Al-Sharadqah & Chernov 2009):
  the algebraic fit :math:`A z + B x + C y + D = 0` (:math:`z = x^2+y^2`) minimising
  :math:`\mathbf a^T M \mathbf a` under a quadratic constraint :math:`\mathbf a^T N \mathbf a = 1`;
  a generalised eigenproblem :math:`M \mathbf a = \eta N \mathbf a`. Hyper has no essential bias.
* ``"geometric"``: Levenberg–Marquardt on the orthogonal distances :math:`|p_i - c| - r`,
  seeded by Taubin (Chernov & Lesort 2005).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import _core
from ._circles import arc_span, points_2d
from .errors import DegenerateFitError, ParameterError, TwolinkError

__all__ = [
    "Circle",
    "CircleFit",
    "fit_circle",
    "tangent_angles",
    "via_point",
    "report_code_via_point",
    "segment_distance",
    "fit_bias_study",
]


@dataclass(frozen=True)
class Circle:
    """A circle (an obstacle) with centre ``(x, y)`` and radius ``r`` (m), ``r > 0``.

    Parameters
    ----------
    x, y : float
        Centre (m).
    r : float
        Radius (m), > 0.

    Examples
    --------
    >>> c = Circle(1.0, 0.5, 0.1)
    >>> round(c.distance(1.3, 0.5), 12)  # signed distance of a point to the circle's boundary
    0.2
    >>> Circle(0, 0, -1)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: the radius r must be a finite number > 0 m, got -1
    """

    x: float
    y: float
    r: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "r"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise ParameterError(f"Circle.{name} must be a finite number (m), got {v!r}")
            object.__setattr__(self, name, float(v))
        if not self.r > 0:
            raise ParameterError(f"the radius r must be a finite number > 0 m, got {self.r:g}")

    @property
    def center(self) -> np.ndarray:
        """The centre ``(x, y)`` as an array (m)."""
        return np.array([self.x, self.y])

    def distance(self, x, y) -> np.ndarray | float:
        """Signed distance (m) of points to the boundary: positive outside, negative inside.

        Parameters
        ----------
        x, y : float or array_like
            Point coordinates (m); arrays broadcast.
        """
        d = np.hypot(np.asarray(x, dtype=float) - self.x, np.asarray(y, dtype=float) - self.y) - self.r
        return float(d) if np.ndim(d) == 0 else d

    def inflated(self, margin: float) -> "Circle":
        """The same centre with radius ``r + margin``.

        Parameters
        ----------
        margin : float
            Added to the radius (m); the result must still have ``r > 0``.
        """
        return Circle(self.x, self.y, self.r + margin)


@dataclass(frozen=True)
class CircleFit:
    """Result of :func:`twolink.geometry.fit_circle`.

    Attributes
    ----------
    circle : twolink.geometry.Circle
    residual : float
        RMS orthogonal distance of the points to the fitted circle (m).
    method : str
        One of :attr:`METHODS`.
    n : int
        Number of points.
    arc : float
        Angular span of the points seen from the fitted centre (rad), see :func:`arc_span`.
    cov : ndarray, shape (3, 3)
        Approximate covariance of ``(x, y, r)`` (m^2) from the residuals and the Jacobian of the
        orthogonal distances at the fitted circle, :math:`s^2 (J^T J)^{-1}`; it grows quickly
        as the arc gets shorter.

    Examples
    --------
    >>> from twolink.geometry import fit_circle
    >>> a = np.linspace(0, np.pi, 9)
    >>> f = fit_circle(np.column_stack([np.cos(a), np.sin(a)]))
    >>> f.n, round(f.residual, 12), round(float(np.degrees(f.arc)), 6)
    (9, 0.0, 180.0)
    """

    #: The accepted ``method`` values of :func:`fit_circle`.
    METHODS: ClassVar[tuple[str, ...]] = ("kasa", "pratt", "taubin", "hyper", "geometric")

    circle: Circle
    residual: float
    method: str
    n: int
    arc: float
    cov: np.ndarray

    @property
    def sigma_r(self) -> float:
        """Standard error of the radius (m), from :attr:`cov`."""
        return float(np.sqrt(max(self.cov[2, 2], 0.0)))

    @property
    def sigma_center(self) -> float:
        """Standard error of the centre (m, the root of the summed variances of x and y)."""
        return float(np.sqrt(max(self.cov[0, 0] + self.cov[1, 1], 0.0)))


def _wrap_angle(a):
    """Wrap angles to ``[-pi, pi)``.

    Parameters
    ----------
    a : array_like
        Angles (rad).

    Examples
    --------
    >>> round(float(_wrap_angle(3 * np.pi / 2)), 6)
    -1.570796
    """
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def _check_degenerate(p: np.ndarray) -> tuple[np.ndarray, float]:
    n = p.shape[0]
    if n < 3:
        raise DegenerateFitError(f"a circle fit needs at least 3 points, got {n}")
    mean = p.mean(axis=0)
    c = p - mean
    scale = float(np.sqrt((c**2).sum(axis=1).mean()))
    if scale < 1e-12 * max(1.0, float(np.abs(mean).max())):
        raise DegenerateFitError(f"the {n} points coincide (spread {scale:.3g} m): no circle through them")
    s = np.linalg.svd(c / scale, compute_uv=False)
    if s[1] < 1e-9 * s[0]:
        raise DegenerateFitError(f"the {n} points are collinear: no finite circle passes through them")
    return mean, scale


def _from_algebraic(a: np.ndarray, mean: np.ndarray, scale: float, method: str) -> Circle:
    A, B, C, D = a
    if abs(A) < 1e-12 * max(1.0, float(np.abs(a).max())):
        raise DegenerateFitError(f"{method} fit: the points are (nearly) collinear, the fitted radius is infinite")
    xc, yc = -B / (2 * A), -C / (2 * A)
    rr = (B * B + C * C - 4 * A * D) / (4 * A * A)
    if not rr > 0:
        raise DegenerateFitError(f"{method} fit gave no real circle (r^2 = {rr:.3g})")
    return Circle(mean[0] + scale * xc, mean[1] + scale * yc, scale * math.sqrt(rr))


def _algebraic(c: np.ndarray, method: str) -> np.ndarray:
    """Generalised-eigenvector fit of A z + B x + C y + D = 0 on centred, scaled points ``c``."""
    z = (c**2).sum(axis=1)
    Z = np.column_stack([z, c, np.ones(len(c))])
    M = Z.T @ Z / len(c)
    zm = z.mean()
    if method == "pratt":
        N = np.array([[0, 0, 0, -2.0], [0, 1, 0, 0], [0, 0, 1, 0], [-2, 0, 0, 0]])
    elif method == "taubin":
        N = np.array([[4 * zm, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 0.0]])
    else:  # hyper = 2 Taubin - Pratt
        N = np.array([[8 * zm, 0, 0, 2.0], [0, 1, 0, 0], [0, 0, 1, 0], [2, 0, 0, 0]])
    # M a = eta N a  <=>  N a = (1/eta) M a; M is positive definite for points not on a circle, but
    # exactly cocircular points make it singular, so solve the symmetric problem through M's eigenbasis.
    w, V = np.linalg.eigh(M)
    w = np.maximum(w, 1e-14 * w.max())
    S = V / np.sqrt(w)  # M^{-1/2} basis: S^T M S = I
    mu, U = np.linalg.eigh(S.T @ N @ S)  # a = S u, a^T N a = mu, a^T M a = 1, eta = 1 / mu
    # the minimum of a^T M a / a^T N a over a^T N a > 0 is the largest positive mu
    k = int(np.argmax(mu))
    if not mu[k] > 0:
        raise DegenerateFitError(f"{method} fit: no admissible solution (constraint not positive)")
    return S @ U[:, k]


def _residuals(p: np.ndarray, xc: float, yc: float, r: float) -> tuple[np.ndarray, np.ndarray]:
    """The geometric residuals r_i = |p_i - c| - r of the points ``p`` (n, 2), and their Jacobian (n, 3) in (xc, yc, r)."""
    dx, dy = p[:, 0] - xc, p[:, 1] - yc
    rho = np.hypot(dx, dy)
    safe = np.where(rho > 0, rho, 1.0)
    return rho - r, np.column_stack([-dx / safe, -dy / safe, -np.ones_like(rho)])


def _geometric(p: np.ndarray, seed: Circle, max_iter: int = 50, tol: float = 1e-12) -> Circle:
    """Levenberg–Marquardt on r_i = |p_i - c| - r."""
    xc, yc, r = seed.x, seed.y, seed.r
    lam = 1e-3
    f, J = _residuals(p, xc, yc, r)
    cost = float(f @ f)
    for _ in range(max_iter):
        g = J.T @ f
        H = J.T @ J
        for _ in range(20):
            step = np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-15), -g)
            nx, ny, nr = xc + step[0], yc + step[1], r + step[2]
            nf, nJ = _residuals(p, nx, ny, nr)
            ncost = float(nf @ nf)
            if ncost < cost and nr > 0:
                lam = max(lam / 10, 1e-12)
                break
            lam *= 10
        else:  # no step of the 20 lowered the cost
            break
        done = cost - ncost <= tol * max(cost, 1e-300) or float(np.abs(step).max()) < 1e-14 * max(1.0, abs(nr))
        xc, yc, r, f, J, cost = nx, ny, nr, nf, nJ, ncost
        if done:
            break
    return Circle(xc, yc, r)


def fit_circle(points, method: str = "geometric") -> CircleFit:
    """Fit a circle to points in the plane.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Points (m), ``n >= 3``, not all collinear or coincident.
    method : {"kasa", "pratt", "taubin", "hyper", "geometric"}
        See the module docstring. ``"kasa"`` is the report's fit.

    Returns
    -------
    CircleFit

    Raises
    ------
    DegenerateFitError
        Fewer than 3 points, coincident points, or collinear points (no finite circle).

    Examples
    --------
    Exact points on a quarter of the circle centred at (1, 2) with radius 0.5:

    >>> a = np.linspace(0, np.pi / 2, 7)
    >>> pts = np.column_stack([1 + 0.5 * np.cos(a), 2 + 0.5 * np.sin(a)])
    >>> for m in CircleFit.METHODS:
    ...     c = fit_circle(pts, m).circle
    ...     print(m, round(c.x, 9), round(c.y, 9), round(c.r, 9))
    kasa 1.0 2.0 0.5
    pratt 1.0 2.0 0.5
    taubin 1.0 2.0 0.5
    hyper 1.0 2.0 0.5
    geometric 1.0 2.0 0.5
    >>> fit_circle([[0, 0], [1, 1], [2, 2]], "kasa")
    Traceback (most recent call last):
    ...
    twolink.errors.DegenerateFitError: the 3 points are collinear: no finite circle passes through them
    """
    if method not in CircleFit.METHODS:
        raise ParameterError(f"method must be one of {CircleFit.METHODS}, got {method!r}")
    p = points_2d(points)
    mean, scale = _check_degenerate(p)
    c = (p - mean) / scale
    if method == "kasa":
        A = np.column_stack([c, np.ones(len(c))])
        sol, *_ = np.linalg.lstsq(A, -(c**2).sum(axis=1), rcond=None)
        circle = _from_algebraic(np.array([1.0, *sol]), mean, scale, method)
    elif method == "geometric":
        seed = _from_algebraic(_algebraic(c, "taubin"), np.zeros(2), 1.0, "taubin")
        cs = _geometric(c, seed)
        circle = Circle(mean[0] + scale * cs.x, mean[1] + scale * cs.y, scale * cs.r)
    else:
        circle = _from_algebraic(_algebraic(c, method), mean, scale, method)
    res, J = _residuals(p, circle.x, circle.y, circle.r)  # the covariance from the Jacobian at the fit
    s2 = float(res @ res) / max(1, len(res) - 3)
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = np.full((3, 3), np.inf)
    cov.setflags(write=False)
    return CircleFit(circle, float(np.sqrt(np.mean(res**2))), method, int(p.shape[0]), arc_span(p, circle.center), cov)


def tangent_angles(point, circle: Circle) -> tuple[float, float]:
    r"""Angles (around the centre, from +X0) of the two tangent points seen from an outside ``point``.

    They are :math:`\varphi \pm \arccos(r / |PO|)` with :math:`\varphi` the direction from the
    centre O to the point P. The first is the tangent point on the *left* of the ray P -> O.

    Parameters
    ----------
    point : pair of float
        P (m), outside the circle.
    circle : Circle

    Examples
    --------
    >>> a, b = tangent_angles((2.0, 0.0), Circle(0.0, 0.0, 1.0))
    >>> round(float(np.degrees(a)), 9), round(float(np.degrees(b)), 9)
    (-60.0, 60.0)
    """
    P = np.asarray(point, dtype=float)
    v = P - circle.center
    dist = float(np.hypot(*v))
    if not dist > circle.r:
        raise ParameterError(
            f"point {tuple(P.round(6))} is not outside the circle (distance {dist:.6g} m from the centre <= r = {circle.r:.6g} m)"
        )
    phi, alpha = math.atan2(v[1], v[0]), math.acos(circle.r / dist)
    return phi - alpha, phi + alpha


def via_point(
    start,
    goal,
    circle: Circle,
    margin: float = 0.025,
    side: str = "right",
    *,
    construction: str = "tangent",
    shift: bool = False,
) -> np.ndarray:
    r"""The via point D of the shortest two-segment path start -> D -> goal around a circle.

    With ``construction="tangent"`` D is the intersection of the tangent from the start B and the
    tangent from the goal C to the circle inflated by ``margin`` (on the chosen side): with tangent
    points at angles :math:`\theta_B, \theta_C` around the centre O and
    :math:`\Delta = \mathrm{wrap}(\theta_C - \theta_B)`,

    .. math:: D = O + \frac{r}{\cos(\Delta/2)} \begin{pmatrix}\cos(\theta_B + \Delta/2)\\ \sin(\theta_B + \Delta/2)\end{pmatrix}

    so both legs BD and DC just touch the inflated circle (Alexopoulos & Griffin 1992).

    Parameters
    ----------
    start, goal : pair of float
        B and C (m); both must lie outside the inflated circle.
    circle : Circle
    margin : float
        Safety margin added to the radius (m); the report used 0.025.
    side : {"right", "left"}
        Pass the circle on this side of the directed line start -> goal. For trajectory A
        (heading down and right) ``"right"`` is the side toward the base, the report's choice
        ("the point under the obstacle").
    construction : {"tangent", "secant"}
        ``"secant"``: the model of the original code's via point in an earlier edition of this book (the
        code itself is :func:`report_code_via_point`): D on the inflated circle, on the normal to BC
        through O, so the legs BD and DC are secants that cut into the inflated circle, and only the
        margin keeps them off the real one.
    shift : bool
        The report's shift rule (from its text): if D's x exceeds :math:`x_O - r`, move it to
        :math:`x_O - r - 0.05` m (to keep the links away from the obstacle).

    Returns
    -------
    ndarray, shape (2,)

    Examples
    --------
    >>> D = via_point((-2.0, 0.0), (2.0, 0.0), Circle(0.0, 0.0, 1.0), margin=0.0, side="left")
    >>> D.round(6)  # on the y axis at r / sin(alpha), alpha = acos(1/2)
    array([0.      , 1.154701])
    """
    if side not in ("left", "right"):
        raise ParameterError(f"side must be 'left' or 'right', got {side!r}")
    if construction not in ("tangent", "secant"):
        raise ParameterError(f"construction must be 'tangent' or 'secant', got {construction!r}")
    if not (math.isfinite(margin) and margin >= 0):
        raise ParameterError(f"margin must be finite and >= 0 m, got {margin!r}")
    B, C = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    big = circle.inflated(margin) if margin > 0 else circle
    O, r = big.center, big.r  # noqa: E741
    for name, P in (("start", B), ("goal", C)):
        if not np.hypot(*(P - O)) > r:
            raise ParameterError(
                f"the {name} {tuple(P.round(4))} lies inside the circle inflated by the margin (r + margin = {r:.4g} m)"
            )
    if construction == "secant":
        u = (C - B) / np.hypot(*(C - B))
        n = np.array([u[1], -u[0]]) if side == "right" else np.array([-u[1], u[0]])
        D = O + r * n
    else:
        bL, bR = tangent_angles(B, big)
        cL, cR = tangent_angles(C, big)
        # passing on the right of B -> C uses B's tangent on the left of the ray B -> O ... see tests
        thB, thC = (bR, cL) if side == "right" else (bL, cR)
        delta = float(_wrap_angle(thC - thB))
        if abs(delta) > np.pi - 1e-9:
            raise ParameterError("the tangents from start and goal are parallel: no via point on this side")
        mid = thB + delta / 2
        D = O + r / math.cos(delta / 2) * np.array([math.cos(mid), math.sin(mid)])
    return _shift_rule(D, circle) if shift else D


def _shift_rule(D: np.ndarray, circle: Circle) -> np.ndarray:
    """The report's shift rule: a D right of the circle's leftmost point moves to 0.05 m left of it."""
    return np.array([circle.x - circle.r - 0.05, D[1]]) if D[0] > circle.x - circle.r else D


def _secant_lines(P: np.ndarray, O: np.ndarray, r: float) -> list[tuple[np.ndarray, np.ndarray]]:  # noqa: E741
    """The two lines of findviapoint.m through P: towards the points where the circle about P of radius |PO| meets the obstacle.

    Those points X satisfy |PX| = |PO| = d and |OX| = r, so each line leaves the direction P -> O by
    the angle beta with cos beta = 1 - r^2 / (2 d^2): slightly less than the tangent's arcsin(r/d), so
    each line cuts into the circle, by r (1 - sqrt(1 - r^2 / (4 d^2))) at its deepest.
    """
    v = O - P
    d = float(np.hypot(*v))
    beta = math.acos(1.0 - r * r / (2.0 * d * d))
    u = v / d
    return [
        (P, np.array([u[0] * math.cos(b) - u[1] * math.sin(b), u[0] * math.sin(b) + u[1] * math.cos(b)])) for b in (beta, -beta)
    ]


def report_code_via_point(start, goal, circle: Circle, margin: float = 0.025, *, shift: bool = True) -> np.ndarray | None:
    r"""The via point of the report's code: ``findviapoint.m`` as ``Task5_main.m`` calls it, with its choice and shift.

    The report's MATLAB code is public (repository ``liaojdl/MCEN90028_2020_SM1_Robotic_Systems``,
    folder ``Assignment4_Matlab_[756560]``). This function does what it does, in this book's terms:

    * the circle is the fit inflated by ``margin`` (``Task5_main.m``: ``RObs+0.025``);
    * no via point (None) if the start or the goal lies inside it (``findviapoint.m``, lines 32-42), or
      if the straight segment start-goal misses it and passes below it (lines 44-71: its y, at the last
      sample with :math:`x < x_O + 0.05`, is below :math:`y_O - r`); a segment that misses the circle above
      it still gets a via point;
    * from each of start and goal, two lines through the points where the circle about that point of
      radius :math:`|PO|` meets the inflated circle (lines 73-95; the tangent points lie on the circle of
      radius :math:`\sqrt{|PO|^2 - r^2}`, so these are secants, not tangents);
    * the intersections of a line from the start with a line from the goal (up to four, lines 97-104);
      the two nearest the centre (lines 106-125);
    * of those two, the one with the smaller y (``Task5_main.m``, lines 254-258), then the
      shift rule: if its x exceeds :math:`x_O - r` of the *uninflated* fit, it moves to
      :math:`x_O - r - 0.05` m (lines 259-262).

    Parameters
    ----------
    start, goal : pair of float
        B and C (m): the report's code passes trajectory A's fixed start and goal,
        ``findviapoint([0.71,1.08],[1.485,0.041],...)``, whatever the arm's position.
    circle : Circle
        The fitted obstacle (uninflated).
    margin : float
        The safety offset (m), 0.025 in the code.
    shift : bool
        Apply the shift rule (``Task5_main.m`` does; False shows ``findviapoint.m``'s own point).

    Returns
    -------
    ndarray, shape (2,), or None

    Examples
    --------
    >>> D = report_code_via_point((0.71, 1.08), (1.485, 0.041), Circle(1.2, 0.55, 0.1))
    >>> D.round(4)  # below the obstacle, toward the base
    array([1.0996, 0.4759])
    >>> report_code_via_point((0.71, 1.08), (1.485, 0.041), Circle(0.9, 0.3, 0.1)).round(4)  # the path passes above it
    array([0.7834, 0.1987])
    >>> report_code_via_point((0.71, 1.08), (1.485, 0.041), Circle(1.5, 0.9, 0.1)) is None  # the path passes below
    True
    """
    if not (math.isfinite(margin) and margin >= 0):
        raise ParameterError(f"margin must be finite and >= 0 m, got {margin!r}")
    B, C = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    O, r = circle.center, circle.r + margin  # noqa: E741
    if not (np.hypot(*(B - O)) > r and np.hypot(*(C - O)) > r):
        return None
    # the segment as the code samples it (its count, round(|dy| + |dx| / (r/100)), as written there)
    n = round(abs(C[1] - B[1]) + abs(C[0] - B[0]) / (r / 100))
    xs, ys = np.linspace(B[0], C[0], n), np.linspace(B[1], C[1], n)
    if not ((xs - O[0]) ** 2 + (ys - O[1]) ** 2 < r * r).any():  # it misses the circle: above or below it?
        left = np.flatnonzero(xs - O[0] < 0.05)
        if left.size == 0 or ys[left[-1]] < O[1] - r:  # (no such sample: the code stops with an error)
            return None
    cands = []
    for P1, u1 in _secant_lines(B, O, r):
        for P2, u2 in _secant_lines(C, O, r):
            det = u1[0] * (-u2[1]) - u1[1] * (-u2[0])
            if abs(det) < 1e-12:  # parallel lines: MATLAB's solve returns nothing
                continue
            rhs = P2 - P1
            s1 = (rhs[0] * (-u2[1]) - rhs[1] * (-u2[0])) / det
            cands.append(P1 + s1 * u1)
    near = sorted(cands, key=lambda X: float(np.hypot(*(X - O))))[:2]
    D = min(near, key=lambda X: float(X[1]))
    return _shift_rule(D, circle) if shift else D


def segment_distance(points, a, b) -> np.ndarray:
    """Distance (m) from points to the segment(s) ``a``-``b``; all broadcast over leading axes.

    Parameters
    ----------
    points : array_like, shape (..., 2)
    a, b : array_like, shape (..., 2)
        End points of the segments.

    Examples
    --------
    >>> segment_distance([[0.5, 1.0], [2.0, 0.0], [-3.0, 4.0]], [0.0, 0.0], [1.0, 0.0])
    array([1., 1., 5.])
    """
    p, a, b = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (points, a, b)))
    out = np.empty(p.shape[:-1])
    for i in np.ndindex(out.shape):  # the arm's clearance formula, _core.segment_offset, point by point
        _, dx, dy = _core.segment_offset(a[i][0], a[i][1], b[i][0], b[i][1], p[i][0], p[i][1])
        out[i] = math.hypot(dx, dy)
    return out


def fit_bias_study(
    spans_deg,
    methods=CircleFit.METHODS,
    *,
    r: float = 0.15,
    sigma: float = 0.001,
    n_points: int = 30,
    trials: int = 200,
    seed: int = 0,
) -> dict:
    """Monte Carlo of the fitted radius on short arcs: for each method and arc span, fit ``trials``
    noisy arcs (``n_points`` equally spaced points, Gaussian noise ``sigma`` m on both coordinates)
    of a circle of radius ``r``.

    Parameters
    ----------
    spans_deg : array_like
        Arc spans (deg).
    methods : sequence of str
    r, sigma : float
        Radius and noise (m).
    n_points, trials, seed : int

    Returns
    -------
    dict
        ``{"spans": (S,), method: (S, trials) fitted radii}``; a fit that fails counts as NaN.

    Examples
    --------
    >>> out = fit_bias_study([90.0], ["kasa", "hyper"], trials=50)
    >>> out["kasa"].shape, bool(np.nanmedian(out["kasa"]) < np.nanmedian(out["hyper"]))
    ((1, 50), True)
    """
    spans = np.asarray(spans_deg, dtype=float)
    rng = np.random.default_rng(seed)
    out = {"spans": spans}
    noise = rng.standard_normal((spans.size, trials, n_points, 2)) * sigma
    start = rng.uniform(0, 2 * np.pi, (spans.size, trials))
    for m in methods:
        if m not in CircleFit.METHODS:
            raise ParameterError(f"method must be one of {CircleFit.METHODS}, got {m!r}")
        radii = np.full((spans.size, trials), np.nan)
        for i, span in enumerate(np.radians(spans)):
            for j in range(trials):
                a = start[i, j] + np.linspace(0, span, n_points)
                pts = np.column_stack([r * np.cos(a), r * np.sin(a)]) + noise[i, j]
                try:
                    radii[i, j] = fit_circle(pts, m).circle.r
                except TwolinkError:
                    pass
        out[m] = radii
    return out
