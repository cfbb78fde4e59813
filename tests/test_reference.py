"""Joint references of task-space trajectories (Chapter 3) and the chapter's data."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twolink import RobotParams, ShapeError, UnreachableError
from twolink.gains import REPORT_GAINS_WITH_G, JointPID, PIDGains
from twolink.kinematics import fk, jacobian, within_limits
from twolink.reference import JointReference, tracking_metrics
from twolink.sim import simulate
from twolink.stability import loop_spectral_radius
from twolink.trajectory import TRAJECTORY_A, TRAJECTORY_B, CubicTrajectory

T = np.arange(5001) * 1e-3


def test_trajectory_a_reference_is_exact():
    ref = JointReference(TRAJECTORY_A)
    q, qd, ok = ref.evaluate(T)
    assert ok.all() and ref.crossings.shape == (0, 2)
    x, y = fk(q)
    pos, vel, _ = TRAJECTORY_A.evaluate(T)
    assert np.abs(x - pos[:, 0]).max() < 1e-12 and np.abs(y - pos[:, 1]).max() < 1e-12
    # J qd = task velocity (eq. 24), and qd is the time derivative of q
    assert np.allclose(np.einsum("nij,nj->ni", jacobian(q), qd), vel, atol=1e-12)
    assert np.allclose(np.gradient(q, 1e-3, axis=0)[1:-1], qd[1:-1], atol=1e-5)
    # A starts and ends at the poses of Chapter 2's joint trajectory, (30, 75) -> (-15, 45) deg
    assert np.allclose(np.degrees(q[[0, -1]]), [[30, 75], [-15, 45]], atol=0.12)


@pytest.mark.parametrize("policy", ["hold", "project"])
def test_trajectory_b_reference_never_nan_and_within_limits(policy):
    ref = JointReference(TRAJECTORY_B, policy=policy)
    q, qd, ok = ref.evaluate(T)
    assert np.isfinite(q).all() and np.isfinite(qd).all()
    assert within_limits(q).all() and (q[:, 1] >= 0).all()
    assert 0.72 < ok.mean() < 0.75
    # B starts outside, enters, leaves through the dead zone, comes back
    assert ref.crossings[:, 1].tolist() == [1.0, -1.0, 1.0]
    assert np.allclose(ref.crossings[:, 0], [0.5075, 2.2441, 3.055], atol=1e-3)
    # valid samples follow the task trajectory exactly
    x, y = fk(q[ok])
    pos = TRAJECTORY_B.evaluate(T)[0][ok]
    assert np.abs(x - pos[:, 0]).max() < 1e-12 and np.abs(y - pos[:, 1]).max() < 1e-12


def test_hold_policy_holds_last_valid_pose_with_zero_velocity():
    ref = JointReference(TRAJECTORY_B, policy="hold")
    t_in, t_out, t_back = ref.crossings[:, 0]
    q, qd, ok = ref.evaluate(T)
    lead = T < t_in - 1e-3
    assert np.allclose(q[lead], ref.evaluate(np.array([t_in]))[0][0], atol=1e-9) and (qd[lead] == 0).all()
    gap = (T > t_out + 1e-3) & (T < t_back - 1e-3)
    q_exit = ref.evaluate(np.array([t_out]))[0][0]
    assert np.allclose(q[gap], q_exit, atol=1e-9) and (qd[gap] == 0).all()
    # at the exit the arm is on the q2 = 90 deg limit (the dead zone)
    assert q_exit[1] == pytest.approx(np.pi / 2, abs=1e-6)
    # sampling independent: the value at one time does not depend on the other times asked for
    t = np.array([3.0])
    assert np.array_equal(ref(t)[0], ref(np.array([0.1, 3.0]))[0][1:])


def test_project_policy_is_nearest_point_and_velocity_consistent():
    ref = JointReference(TRAJECTORY_B, policy="project")
    q, qd, ok = ref.evaluate(T)
    # continuous reference whose derivative matches the commanded velocity almost everywhere
    dq = np.gradient(q, 1e-3, axis=0)
    mism = np.abs(dq - qd).max(axis=1)
    assert np.mean(mism < 1e-2) > 0.99
    assert np.abs(np.diff(q, axis=0)).max() < np.radians(2)
    # commanded point is never farther from the target than 0.1 m on B
    xc, yc = ref.commanded(T)
    xr, yr = ref.task(T)
    assert np.hypot(xc - xr, yc - yr).max() < 0.1


def test_fully_unreachable_trajectory():
    far = CubicTrajectory.rest_to_rest([2.0, 0.0], [2.0, 0.5], 1.0)
    with pytest.raises(UnreachableError, match=r"0\.4 m outside.*policy='project'"):
        JointReference(far)
    ref = JointReference(far, policy="project")
    q, qd, ok = ref.evaluate(np.linspace(0, 1, 11))
    assert not ok.any() and np.isfinite(q).all() and np.isfinite(qd).all()


def test_reference_bad_input():
    with pytest.raises(ShapeError, match="CubicTrajectory"):
        JointReference([0.0, 1.0])
    with pytest.raises(ShapeError, match="2 coordinates"):
        JointReference(CubicTrajectory.rest_to_rest([0.0], [1.0], 1.0))
    with pytest.raises(ShapeError, match="policy"):
        JointReference(TRAJECTORY_A, policy="ignore")
    with pytest.raises(ShapeError, match="elbow"):
        JointReference(TRAJECTORY_A, elbow="left")
    with pytest.raises(ShapeError, match="finite"):
        JointReference(TRAJECTORY_A)(np.array([0.0, np.nan]))
    with pytest.raises(ShapeError, match="params"):
        JointReference(TRAJECTORY_A, "course")


@settings(max_examples=60, deadline=None)
@given(
    x0=st.floats(-0.5, 2.0),
    y0=st.floats(-2.0, 2.0),
    x1=st.floats(-0.5, 2.0),
    y1=st.floats(-2.0, 2.0),
    policy=st.sampled_from(["hold", "project"]),
)
def test_random_straight_lines_never_nan(x0, y0, x1, y1, policy):
    tr = CubicTrajectory.rest_to_rest([x0, y0], [x1, y1], 2.0)
    try:
        ref = JointReference(tr, policy=policy)
    except UnreachableError:
        assert policy == "hold"
        return
    q, qd, ok = ref.evaluate(np.linspace(-0.5, 2.5, 301))
    assert np.isfinite(q).all() and np.isfinite(qd).all() and within_limits(q).all()


def test_singular_straight_arm_velocity_is_finite():
    # a path along the outer circle r = L1 + L2 (q2 = 0, det J = 0) up to a pose inside
    tr = CubicTrajectory.rest_to_rest([1.6, 0.0], [1.3, 0.2], 1.0)
    q, qd, ok = JointReference(tr).evaluate(np.linspace(0, 1, 101))
    assert ok.all() and np.isfinite(qd).all()


def hold_spectral_radius(q2, gains, p=None, hold=1e-2):
    """The P-only special case of loop_spectral_radius: K_P alone, no gravity, no friction (eq. eq-sampled-pole)."""
    if not isinstance(gains, PIDGains):
        raise TypeError(f"gains must be a PIDGains, got {type(gains).__name__}")
    q2 = np.asarray(q2, dtype=float)
    p0 = replace(p or RobotParams(), g=0.0, friction=0.0)
    q = np.stack([np.zeros_like(q2), q2], -1).reshape(-1, 2)
    return loop_spectral_radius(q, PIDGains(Kp=gains.Kp), p0, dt=hold, hold=hold).reshape(q2.shape)


def test_hold_spectral_radius_matches_simulation():
    """The coupled sampled loop with the report's gains is unstable for q2 < 43.4 deg (and stable above)."""
    q2 = np.radians(np.linspace(0, 90, 901))
    rho = hold_spectral_radius(q2, REPORT_GAINS_WITH_G)
    edge = np.degrees(q2[np.argmax(rho < 1)])
    assert 43.0 < edge < 44.0
    ctl = JointPID(PIDGains(Kp=REPORT_GAINS_WITH_G.Kp), gravity_compensation=True)
    for q2d, grows in ((10.0, True), (75.0, False)):
        q0 = np.radians([0.0, q2d])
        ref = lambda t, q0=q0: (np.zeros((t.size, 2)) + q0, np.full((t.size, 2), 1e-6))  # noqa: E731
        res = simulate(q0, 0.5, controller=ctl, reference=ref)
        dev = np.abs(res.qd - 1e-6).max(axis=1)
        assert (dev[-1] > 100 * dev[50]) == grows
    with pytest.raises(Exception, match="PIDGains"):
        loop_spectral_radius((0.0, 0.0), "gains")


def test_metrics_and_time_on_limits():
    ref = JointReference(TRAJECTORY_B, policy="hold")
    ctl = JointPID(PIDGains(Kp=(160.0, 30.0), Ki=(0.5, 0.1), Kd=(0.125, 0.005)), gravity_compensation=True)
    res = simulate(ref.q0, 5.0, controller=ctl, reference=ref, joint_limits=True)
    m = tracking_metrics(res, TRAJECTORY_B)
    # the arm waits on the q1 = 60 deg limit until the path enters the workspace at 0.51 s
    assert m["time_on_limit_q1"] == pytest.approx(ref.crossings[0, 0], abs=0.02)
    assert m["max_error"] >= m["rms_error"] >= 0


def test_chapter3_data_has_no_nan():
    """Every array the chapter computes (references, runs, workspace) is finite."""
    from twolink.kinematics import workspace_arcs, workspace_boundary

    arrays = [workspace_boundary(), *workspace_arcs().values()]
    gains = {"report": REPORT_GAINS_WITH_G, "stable": PIDGains(Kp=(160.0, 30.0), Ki=(0.5, 0.1), Kd=(0.125, 0.005))}
    for tr in (TRAJECTORY_A, TRAJECTORY_B):
        for policy in ("hold", "project"):
            ref = JointReference(tr, policy=policy)
            arrays += [*ref.evaluate(T)[:2], *ref.task(T), *ref.commanded(T)]
            for g in gains.values():
                res = simulate(ref.q0, 5.0, controller=JointPID(g, gravity_compensation=True), reference=ref, joint_limits=True)
                arrays += [res.q, res.qd, res.tau, res.x, res.y, res.q_ref, res.qd_ref]
                assert all(np.isfinite(v) for v in tracking_metrics(res, tr).values())
                assert within_limits(res.q, RobotParams()).all()
    for a in arrays:
        assert np.isfinite(np.asarray(a, dtype=float)).all()


def test_chapter3_exercise_solutions_match_independent_derivations():
    """The checks' answers to exercises 3.3-3.5 against closed forms and a second method."""
    from twolink.exercises._base import _REGISTRY

    p = RobotParams()
    # 3.3: nearest approach at the largest |q2| = 120 deg (law of cosines)
    assert _REGISTRY["3.3"].expected(p) == pytest.approx(
        np.sqrt(p.L1**2 + p.L2**2 + 2 * p.L1 * p.L2 * np.cos(np.radians(120.0))), abs=1e-9
    )
    # 3.4: the crossings-based time out of reach against the fraction of a fine grid that is invalid
    ref = JointReference(TRAJECTORY_B)
    t = np.linspace(0.0, 5.0, 500001)
    assert _REGISTRY["3.4"].expected(p) == pytest.approx(5.0 * (1.0 - ref.valid(t).mean()), abs=1e-4)
    # 3.5 (the stable gain factor, now from loop_spectral_radius) is tested against the simulated loop in
    # tests/test_exercises_ch3.py::test_stable_factor_is_where_the_simulated_loop_starts_to_grow


def test_chapter3_claims_hold_for_a_heavier_second_link():
    """What the chapter asserts for any sensible parameters, here with m2 = 2 kg: the criterion predicts the runs."""
    from dataclasses import replace

    p = replace(RobotParams(), m2=2.0)
    stable = PIDGains(Kp=(160.0, 30.0), Ki=REPORT_GAINS_WITH_G.Ki, Kd=REPORT_GAINS_WITH_G.Kd)
    hold, proj = JointReference(TRAJECTORY_B, p, policy="hold"), JointReference(TRAJECTORY_B, p, policy="project")
    assert hold_spectral_radius(hold.q0[1], REPORT_GAINS_WITH_G, p) > 1
    assert hold_spectral_radius(np.radians(np.linspace(0, 90, 901)), stable, p).max() < 1
    runs = {
        name: simulate(ref.q0, 5.0, controller=JointPID(g, gravity_compensation=True), reference=ref, params=p, joint_limits=True)
        for name, ref, g in (("report", hold, REPORT_GAINS_WITH_G), ("hold", hold, stable), ("project", proj, stable))
    }
    v_err = {k: np.abs(r.qd - r.qd_ref).max() for k, r in runs.items()}
    assert v_err["report"] > 3 * v_err["hold"]
    mH, mP = (tracking_metrics(runs[k], TRAJECTORY_B) for k in ("hold", "project"))
    gap = np.hypot(*(np.stack(proj.task(T)) - np.stack(proj.commanded(T)))).max()
    assert gap - 1e-6 <= mP["max_error"] < gap + 0.01
    assert mH["final_error"] > 10 * mP["final_error"]
