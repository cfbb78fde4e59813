"""Plane geometry of Chapter 5: circles, circle fits, tangents, via points, arm clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twolink._circles import arc_span, arm_clearance, dead_zone_radius
from twolink.errors import DegenerateFitError, ParameterError
from twolink.exercises._arms import random_arm
from twolink.geometry import (
    Circle,
    CircleFit,
    fit_circle,
    report_code_via_point,
    segment_distance,
    tangent_angles,
    via_point,
)
from twolink.kinematics import joint_positions


def arc_points(c: Circle, a0: float, a1: float, n: int) -> np.ndarray:
    a = np.linspace(a0, a1, n)
    return np.c_[c.x + c.r * np.cos(a), c.y + c.r * np.sin(a)]


# ---------------------------------------------------------------------------------- circle, sensor


def test_circle_rejects_bad_radius_and_nan():
    for bad in (0.0, -0.1, math.nan, math.inf):
        with pytest.raises(ParameterError):
            Circle(0.0, 0.0, bad)
    with pytest.raises(ParameterError):
        Circle(math.nan, 0.0, 1.0)


# ---------------------------------------------------------------------------------- fits


@pytest.mark.parametrize("method", CircleFit.METHODS)
@pytest.mark.parametrize("span_deg", [360.0, 90.0, 20.0, 5.0])
def test_fits_are_exact_on_exact_points(method, span_deg):
    c = Circle(1.3, -0.2, 0.15)
    pts = arc_points(c, 0.3, 0.3 + math.radians(span_deg), 25)
    f = fit_circle(pts, method).circle
    tol = 1e-9 if span_deg >= 20 else 1e-7
    assert (f.x, f.y, f.r) == pytest.approx((c.x, c.y, c.r), abs=tol)
    assert fit_circle(pts, method).residual < 1e-9


@pytest.mark.parametrize("method", CircleFit.METHODS)
def test_fits_with_noise_on_a_full_circle(method):
    rng = np.random.default_rng(0)
    c = Circle(0.5, 0.5, 0.2)
    a = rng.uniform(0, 2 * np.pi, 200)
    pts = np.c_[c.x + c.r * np.cos(a), c.y + c.r * np.sin(a)] + 0.002 * rng.standard_normal((200, 2))
    f = fit_circle(pts, method)
    assert f.circle.r == pytest.approx(0.2, abs=0.001)
    assert math.hypot(f.circle.x - 0.5, f.circle.y - 0.5) < 0.001
    assert f.residual == pytest.approx(0.002, rel=0.2)
    assert f.sigma_r < 0.001


def short_arc_radii(method, span_deg=30.0, sigma=0.002, trials=300, seed=1):
    rng = np.random.default_rng(seed)
    c = Circle(0.0, 0.0, 0.15)
    out = []
    for _ in range(trials):
        pts = arc_points(c, 0.0, math.radians(span_deg), 30) + sigma * rng.standard_normal((30, 2))
        out.append(fit_circle(pts, method).circle.r)
    return np.array(out)


def test_kasa_is_biased_small_on_short_arcs_hyper_and_geometric_are_not():
    """NOTES 5: Kasa's fit shrinks the circle when noisy points cover a short arc."""
    r = {m: np.median(short_arc_radii(m)) for m in ("kasa", "hyper", "geometric", "taubin")}
    assert r["kasa"] < 0.15 * 0.85  # strongly biased toward small circles
    for m in ("hyper", "geometric", "taubin"):
        assert abs(r[m] - 0.15) < abs(r["kasa"] - 0.15) / 3


def test_fit_covariance_matches_spread():
    radii = short_arc_radii("geometric", span_deg=60.0, sigma=0.001, trials=200, seed=3)
    rng = np.random.default_rng(4)
    pts = arc_points(Circle(0.0, 0.0, 0.15), 0.0, math.radians(60.0), 30) + 0.001 * rng.standard_normal((30, 2))
    s = fit_circle(pts, "geometric").sigma_r
    assert s == pytest.approx(radii.std(), rel=0.5)


@pytest.mark.parametrize("method", CircleFit.METHODS)
def test_degenerate_inputs_raise_clear_errors(method):
    with pytest.raises(DegenerateFitError, match="at least 3"):
        fit_circle([[0, 0], [1, 1]], method)
    with pytest.raises(DegenerateFitError, match="coincide"):
        fit_circle([[0.3, 0.3]] * 5, method)
    with pytest.raises(DegenerateFitError, match="collinear"):
        fit_circle(np.c_[np.linspace(0, 1, 6), 2 * np.linspace(0, 1, 6) + 1], method)
    with pytest.raises(Exception, match="shape"):
        fit_circle([1, 2, 3], method)
    with pytest.raises(Exception, match="finite"):
        fit_circle([[0, 0], [1, np.nan], [2, 0]], method)


def test_fit_rejects_unknown_method():
    with pytest.raises(ParameterError, match="method must be one of"):
        fit_circle([[0, 1], [1, 0], [0, -1]], "circfit")


def test_arc_span():
    c = Circle(0.0, 0.0, 1.0)
    assert arc_span(arc_points(c, 3.0, 3.0 + 1.0, 10), (0, 0)) == pytest.approx(1.0)  # across the +-pi seam
    assert arc_span(arc_points(c, 0.0, 2 * np.pi, 9)[:-1], (0, 0)) == pytest.approx(2 * np.pi * 7 / 8)


# ---------------------------------------------------------------------------------- tangents, via point


def line_distance(O, A, B):  # noqa: E741
    """Distance of O from the infinite line AB."""
    u = (B - A) / np.linalg.norm(B - A)
    w = O - A
    return abs(u[0] * w[1] - u[1] * w[0])


@settings(max_examples=200, deadline=None)
@given(
    bx=st.floats(-3, -1.2),
    by=st.floats(-1, 1),
    cx=st.floats(1.2, 3),
    cy=st.floats(-1, 1),
    ox=st.floats(-0.3, 0.3),
    oy=st.floats(-0.3, 0.3),
    r=st.floats(0.05, 0.8),
    margin=st.floats(0, 0.1),
    side=st.sampled_from(["left", "right"]),
)
def test_via_point_legs_are_tangent(bx, by, cx, cy, ox, oy, r, margin, side):
    B, C, O = np.array([bx, by]), np.array([cx, cy]), np.array([ox, oy])  # noqa: E741
    circle = Circle(ox, oy, r)
    R = r + margin
    try:
        D = via_point(B, C, circle, margin, side)
    except ParameterError:
        return  # parallel tangents: reported, fine
    # both legs touch the inflated circle: distance from O to the line is R, to 1e-9
    assert line_distance(O, B, D) == pytest.approx(R, abs=1e-9)
    assert line_distance(O, D, C) == pytest.approx(R, abs=1e-9)
    # ... and the touching points lie on the segments (the legs do not cut it)
    assert segment_distance(O, B, D) >= R - 1e-9
    assert segment_distance(O, D, C) >= R - 1e-9
    # D is on the requested side of B -> C
    u = C - B
    cross = u[0] * (D - B)[1] - u[1] * (D - B)[0]
    cross_o = u[0] * (O - B)[1] - u[1] * (O - B)[0]
    assert (cross > cross_o) == (side == "left")


def test_tangent_angles_touch():
    c = Circle(0.2, -0.1, 0.3)
    P = np.array([1.0, 0.5])
    for a in tangent_angles(P, c):
        T = c.center + c.r * np.array([math.cos(a), math.sin(a)])
        assert np.dot(T - c.center, P - T) == pytest.approx(0.0, abs=1e-12)  # radius perpendicular to PT
    with pytest.raises(ParameterError, match="not outside"):
        tangent_angles((0.25, -0.1), c)


def test_via_point_options_of_the_report():
    c = Circle(0.0, 0.0, 1.0)
    B, C = np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    # secant: on the inflated circle, straight out on the normal of BC
    D = via_point(B, C, c, 0.025, "left", construction="secant")
    assert D == pytest.approx([0.0, 1.025])
    assert segment_distance(c.center, B, D) < 1.0  # its legs cut into the true circle
    # shift rule: x moved to x_O - r - 0.05 when D lies right of the circle's left edge
    D = via_point(B, C, c, 0.025, "left", shift=True)
    assert D == pytest.approx([-1.05, 1.025 / math.sin(math.acos(1.025 / 2))])
    with pytest.raises(ParameterError, match="inside the circle"):
        via_point((0.5, 0.0), C, c)
    with pytest.raises(ParameterError, match="side"):
        via_point(B, C, c, side="below")


# ---------------------------------------------------------------------------------- clearance


@settings(max_examples=100, deadline=None)
@given(
    q1=st.floats(-np.pi, np.pi),
    q2=st.floats(-np.pi, np.pi),
    x=st.floats(-1.8, 1.8),
    y=st.floats(-1.8, 1.8),
    r=st.floats(0.01, 0.5),
)
def test_arm_clearance_matches_dense_sampling(q1, q2, x, y, r):
    c = Circle(x, y, r)
    pts = joint_positions([q1, q2])
    s = np.linspace(0, 1, 2001)[:, None]
    dense = np.vstack([pts[0] + s * (pts[1] - pts[0]), pts[1] + s * (pts[2] - pts[1])])
    brute = np.hypot(dense[:, 0] - x, dense[:, 1] - y).min() - r
    got = float(arm_clearance([q1, q2], c))
    assert got <= brute + 1e-12
    assert got == pytest.approx(brute, abs=1.6 / 2000)


def test_dead_zone_radius():
    assert dead_zone_radius() == pytest.approx(math.sqrt(1.0**2 + 0.6**2), abs=1e-12)


@pytest.mark.parametrize("seed", range(20))
def test_dead_zone_radius_is_the_closest_the_end_effector_comes_on_any_arm(seed):
    """eq-deadzone against a dense sweep of the elbow over its limits (the distance does not depend on q1): on arms
    whose q2 limits are not +-90 deg, and asymmetric, sqrt(L1^2 + L2^2) is not the dead zone."""
    p = random_arm(np.random.default_rng(seed))
    q2 = np.linspace(*p.q2_limits, 200001)
    brute = float(np.hypot(*joint_positions(np.column_stack([np.zeros_like(q2), q2]), p)[:, -1].T).min())
    assert dead_zone_radius(p) == pytest.approx(brute, abs=1e-6)
    if not np.isclose(np.abs(p.q2_limits).max(), np.pi / 2, atol=1e-3):
        assert abs(dead_zone_radius(p) - math.hypot(p.L1, p.L2)) > 1e-4


def _circle_circle(P, R, O, r):  # noqa: E741
    """Both intersections of the circle (P, R) with the circle (O, r): the radical-line construction."""
    d = math.dist(P, O)
    a = (R * R - r * r + d * d) / (2 * d)
    h = math.sqrt(R * R - a * a)
    M = np.asarray(P) + a * (np.asarray(O) - np.asarray(P)) / d
    n = np.array([-(O[1] - P[1]), O[0] - P[0]]) / d
    return M + h * n, M - h * n


def _line_meet(P, X, Q, Y):
    """Where the line P-X meets the line Q-Y (None if parallel)."""
    A = np.c_[np.subtract(X, P), np.subtract(Q, Y)]
    if abs(np.linalg.det(A)) < 1e-12:
        return None
    s = np.linalg.solve(A, np.subtract(Q, P))
    return np.asarray(P) + s[0] * np.subtract(X, P)


@pytest.mark.parametrize("ox, oy, r", [(1.2, 0.55, 0.1), (1.41, 0.43, 0.15), (1.06, 0.74, 0.136), (0.9, 0.3, 0.1)])
def test_report_code_via_point_is_findviapoints_construction(ox, oy, r):
    """findviapoint.m, rebuilt another way: the circles about B and C of radius |BO|, |CO| meet the inflated circle;
    the lines through those points meet pairwise; the two meetings nearest O; the lower one; the shift rule."""
    B, C, O, rr = (0.71, 1.08), (1.485, 0.041), (ox, oy), r + 0.025  # noqa: E741
    X = [_circle_circle(P, math.dist(P, O), O, rr) for P in (B, C)]
    meets = [m for xb in X[0] for xc in X[1] if (m := _line_meet(B, xb, C, xc)) is not None]
    near = sorted(meets, key=lambda m: math.dist(m, O))[:2]
    D = min(near, key=lambda m: m[1])
    assert report_code_via_point(B, C, Circle(ox, oy, r), 0.025, shift=False) == pytest.approx(D, abs=1e-9)
    if D[0] > ox - r:
        D = np.array([ox - r - 0.05, D[1]])
    assert report_code_via_point(B, C, Circle(ox, oy, r), 0.025) == pytest.approx(D, abs=1e-9)
    # the lines are secants: each passes inside the inflated circle, by r (1 - sqrt(1 - r^2 / 4 d^2))
    for P, xs in zip((B, C), X):
        d = math.dist(P, O)
        for x in xs:
            u = (np.subtract(x, P)) / np.linalg.norm(np.subtract(x, P))
            depth = rr - abs(u[0] * (O[1] - P[1]) - u[1] * (O[0] - P[0]))
            assert depth == pytest.approx(rr * (1 - math.sqrt(1 - rr * rr / (4 * d * d))), abs=1e-12) and depth > 0


def test_report_code_via_point_keeps_the_path_when_the_code_does():
    B, C = (0.71, 1.08), (1.485, 0.041)
    assert report_code_via_point(B, C, Circle(1.5, 0.9, 0.1)) is None  # the straight line passes below the circle
    assert report_code_via_point(B, C, Circle(0.72, 1.08, 0.1)) is None  # the start lies inside the inflated circle
    assert report_code_via_point(B, C, Circle(0.9, 0.3, 0.1)) is not None  # above it: the code still plans a detour
    with pytest.raises(ParameterError, match="margin"):
        report_code_via_point(B, C, Circle(1.2, 0.55, 0.1), -0.1)
