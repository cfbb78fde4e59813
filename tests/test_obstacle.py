"""Chapter 5: sensor, circle fits, via point, clearance, and the avoidance protocol."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twolink.errors import ParameterError
from twolink.geometry import (
    FIT_METHODS,
    Circle,
    DegenerateFitError,
    arc_span,
    arm_clearance,
    dead_zone_radius,
    fit_circle,
    segment_distance,
    tangent_angles,
    via_point,
)
from twolink.kinematics import joint_positions
from twolink.obstacle import (
    CASES,
    NO_READING,
    OUTCOMES,
    Sensor,
    _TaskPIFast,
    classify,
    evaluate,
    plan_detour,
    random_obstacle,
    run_avoidance,
)
from twolink.taskspace import REPORT_TASK_GAINS_WITH_G, TaskSpacePI, joint_velocity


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


def test_sensor_outside_inside_and_out_of_range():
    c = Circle(1.2, 0.4, 0.1)
    s = Sensor(c)
    # outside: distance to the nearest point and its direction; eq. 33 lands on the circle
    for P in [(1.2, 0.7), (1.45, 0.4), (1.0, 0.2), (1.3, 0.61)]:
        d, th = s.read(*P)
        rho = math.hypot(P[0] - c.x, P[1] - c.y)
        assert d == pytest.approx(rho - c.r, abs=1e-15)
        N = (P[0] + d * math.cos(th), P[1] + d * math.sin(th))
        assert math.hypot(N[0] - c.x, N[1] - c.y) == pytest.approx(c.r, abs=1e-12)
        # the nearest point lies on the segment from P to the centre
        assert segment_distance(N, P, c.center) == pytest.approx(0.0, abs=1e-12)
    # inside: the nearest boundary point is away from the centre
    d, th = s.read(1.25, 0.4)
    assert d == pytest.approx(0.05) and th == pytest.approx(0.0)
    # beyond range: both 1000
    assert s.read(1.2, 0.4 + 0.1 + 0.36) == (NO_READING, NO_READING)
    assert s.read(1.2, 0.4 + 0.1 + 0.34)[0] == pytest.approx(0.34)


def test_sensor_noise_is_seeded():
    c = Circle(1.2, 0.4, 0.1)
    a = [Sensor(c, noise=0.002, seed=5).read(1.2, 0.7) for _ in range(3)]
    b = [Sensor(c, noise=0.002, seed=5).read(1.2, 0.7) for _ in range(3)]
    assert a == b
    s = Sensor(c, noise=0.002, seed=1)
    ds = np.array([s.read(1.2, 0.7)[0] for _ in range(2000)])
    assert abs(ds.mean() - 0.2) < 3 * 0.002 / math.sqrt(2000) * 1.5
    assert ds.std() == pytest.approx(0.002, rel=0.1)


# ---------------------------------------------------------------------------------- fits


@pytest.mark.parametrize("method", FIT_METHODS)
@pytest.mark.parametrize("span_deg", [360.0, 90.0, 20.0, 5.0])
def test_fits_are_exact_on_exact_points(method, span_deg):
    c = Circle(1.3, -0.2, 0.15)
    pts = arc_points(c, 0.3, 0.3 + math.radians(span_deg), 25)
    f = fit_circle(pts, method).circle
    tol = 1e-9 if span_deg >= 20 else 1e-7
    assert (f.x, f.y, f.r) == pytest.approx((c.x, c.y, c.r), abs=tol)
    assert fit_circle(pts, method).residual < 1e-9


@pytest.mark.parametrize("method", FIT_METHODS)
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


@pytest.mark.parametrize("method", FIT_METHODS)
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


# ---------------------------------------------------------------------------------- protocol


def test_fast_task_pi_matches_taskspace_module():
    rng = np.random.default_rng(2)
    slow, fast = TaskSpacePI(REPORT_TASK_GAINS_WITH_G), _TaskPIFast(REPORT_TASK_GAINS_WITH_G, 0.01, 1e-2)
    for _ in range(20):
        p, pr, vr = rng.normal(size=(3, 2))
        a = slow.command(p, pr, vr)
        b = np.array(fast.command(*p, *pr, *vr))
        assert b == pytest.approx(a, abs=1e-14)
        J = rng.normal(size=(2, 2))
        assert fast.joint_velocity(J, *a) == pytest.approx(joint_velocity(J, a, damping=1e-2), abs=1e-12)


def test_fast_conversion_follows_a_damping_rule():
    from twolink.kinematics import jacobian
    from twolink.taskspace import DampingRule, singular_values

    rule = DampingRule(epsilon=0.05, lambda_max=0.05)
    fast = _TaskPIFast(REPORT_TASK_GAINS_WITH_G, 0.01, rule)
    for q2 in np.radians([0.5, 3.0, 20.0, 80.0]):  # inside and outside the damped band
        J = jacobian([0.3, q2])
        lam = rule(singular_values(J)[1])
        ref = joint_velocity(J, [0.1, -0.2], damping=lam) if lam > 0 else np.linalg.solve(J, [0.1, -0.2])
        assert fast.joint_velocity(J, 0.1, -0.2) == pytest.approx(ref, abs=1e-12)


def test_run_avoidance_starts_on_trajectory_a():
    from twolink.taskspace import start_configuration
    from twolink.trajectory import TRAJECTORY_A

    res = run_avoidance(Circle(5.0, 5.0, 0.1))
    assert res.q[0] == pytest.approx(start_configuration(TRAJECTORY_A), abs=1e-12)
    with pytest.raises(ParameterError, match="damping"):
        run_avoidance(Circle(5.0, 5.0, 0.1), damping=0.0)


def test_generator_is_seeded_and_labels_are_ground_truth():
    for seed in range(6):
        c, case = random_obstacle(seed)
        assert (c, case) == random_obstacle(seed)
        assert classify(c) == case
        assert Sensor.random(seed).circle == c


def test_generator_case_frequencies():
    cases = [random_obstacle(s, p_cases=(0.3, 0.45, 0.25))[1] for s in range(150)]
    for want, p in zip(CASES, (0.3, 0.45, 0.25)):
        n = cases.count(want)
        assert abs(n - 150 * p) < 4 * math.sqrt(150 * p * (1 - p)), (want, n)


def test_plan_detour_is_checked():
    det = plan_detour(0.0, (0.71, 1.08), (0.0, 0.0), Circle(1.4, 0.42, 0.12))
    assert det is not None
    xy = det.trajectory.evaluate(np.linspace(0, 5, 200))[0]
    assert np.hypot(xy[:, 0], xy[:, 1]).min() > dead_zone_radius()
    assert det.clearance >= 0.03
    assert det.trajectory.evaluate([5.0])[0][0] == pytest.approx([1.485, 0.041])


def test_run_avoidance_result_fields_and_errors():
    res = run_avoidance(Circle(1.4, 0.42, 0.12))
    n = res.t.size
    assert res.q.shape == (n, 2) and res.x.shape == res.y.shape == res.d.shape == (n,)
    assert res.outcome in OUTCOMES
    assert res.min_clearance == pytest.approx(float(arm_clearance(res.sim.q, res.circle).min()))
    with pytest.raises(ParameterError, match="strategy"):
        run_avoidance(Circle(1.4, 0.42, 0.12), strategy="teleport")


def test_far_obstacle_is_ignored():
    res = run_avoidance(Circle(3.0, 3.0, 0.1))
    assert res.outcome == "reached" and res.stop_reason is None and res.fit is None
    assert res.t_goal is not None and res.t_goal <= 5.2
    assert np.all(res.d == NO_READING)


@pytest.mark.parametrize("strategy", ["replan", "reactive"])
def test_no_collision_over_many_random_obstacles(strategy):
    outcomes = []
    for seed in range(100, 130):
        s = Sensor.random(seed)
        res = run_avoidance(s.circle, strategy=strategy, seed=seed, noise=0.001)
        assert res.min_clearance >= 0, (seed, s.circle, res.stop_reason)
        assert res.outcome != "collided"
        outcomes.append((s.case, res.outcome))
    # clear obstacles are passed
    clear = [o for c, o in outcomes if c == "clear"]
    assert clear and clear.count("reached") >= len(clear) - 1


def test_evaluate_is_deterministic_across_workers():
    a = evaluate(3, workers=1)
    b = evaluate(3, workers=2)
    assert a == b


def test_joint_loop_fast_path_matches_general_path():
    """The per-period fast path added to JointLoop.step (a float array of shape (2,)) changes nothing."""
    from twolink.control import REPORT_GAINS_WITH_G, JointPID
    from twolink.errors import ShapeError
    from twolink.sim import JointLoop

    loops = [JointLoop(JointPID(REPORT_GAINS_WITH_G), (0.5, 1.2), t_end=0.2, joint_limits=True) for _ in range(2)]
    for k in range(20):
        ref = np.array([0.1 * math.sin(k), -0.2])
        loops[0].step(ref)  # fast path
        loops[1].step(ref.tolist())  # general path
    assert np.array_equal(loops[0].result().q, loops[1].result().q)
    with pytest.raises(ShapeError, match="finite"):
        JointLoop(JointPID(REPORT_GAINS_WITH_G), (0.5, 1.2), t_end=0.2).step(np.array([np.nan, 0.0]))


def test_evaluate_cache_reads_back_the_same_rows_and_keys_on_the_arguments(tmp_path):
    from twolink.obstacle import _cache_file

    rows = evaluate(2, strategies=["replan"], cache=tmp_path, workers=1)
    path = _cache_file(tmp_path, 2, ["replan"], 0, 0.001, {})
    assert path.is_file() and evaluate(2, strategies=["replan"], cache=tmp_path, workers=1) == rows
    evaluate(2, strategies=["replan"], cache=tmp_path, workers=1, noise=0.0)  # other arguments: another file
    assert len(list(tmp_path.glob("evaluate-*.json"))) == 2
    path.write_text("{not json")  # a damaged file is recomputed and overwritten
    assert evaluate(2, strategies=["replan"], cache=tmp_path, workers=1) == rows
    assert evaluate(2, strategies=["replan"], cache=tmp_path, workers=1) == rows
