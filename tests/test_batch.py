"""The batch simulator and the Ziegler-Nichols experiments of twolink.batch."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twolink import RobotParams
from twolink.batch import _batch_simulate as batch_simulate
from twolink.batch import _pulse_reference as pulse_reference
from twolink.batch import joint_tracking_metrics, ku_sweep, step_experiment, step_summary
from twolink.control import effective_inertia, predicted_ultimate
from twolink.errors import ParameterError, ShapeError
from twolink.gains import REPORT_GAINS_WITH_G, JointPID, PIDGains
from twolink.sim import JointLoop, simulate

gains_st = st.tuples(
    *[st.floats(0, 300) for _ in range(2)], *[st.floats(0, 50) for _ in range(2)], *[st.floats(0, 0.2) for _ in range(2)]
)


@given(
    st.lists(gains_st, min_size=1, max_size=4),
    st.sampled_from([(False, False), (True, False), (False, True)]),
    st.tuples(st.floats(-1, 1), st.floats(-1.5, 1.5)),
    st.booleans(),
)
@settings(max_examples=15, deadline=None)
def test_batch_equals_joint_loop_run_by_run(gains, lock, q0, ff):
    ref = np.column_stack([np.linspace(0, 0.5, 15), np.linspace(0.3, -0.2, 15)])
    G = [PIDGains(Kp=g[:2], Ki=g[2:4], Kd=g[4:]) for g in gains]
    b = batch_simulate(G, q0, ref, feedforward=(float(ff), float(ff)), lock=lock)
    for i, g in enumerate(G):
        loop = JointLoop(JointPID(g, gravity_compensation=ff), q0, t_end=0.15, lock=lock)
        try:
            loop.step(ref, n=15)
        except Exception:
            assert b.diverged[i]
            continue
        r = loop.result()
        assert not b.diverged[i]
        np.testing.assert_array_equal(b.q[i], r.q)
        np.testing.assert_array_equal(b.qd[i], r.qd)
        np.testing.assert_array_equal(b.tau[i], r.tau)


def test_a_diverging_run_does_not_spoil_the_others():
    G = np.zeros((3, 3, 2))
    G[:, 0] = [[200, 37.5], [1e5, 1e5], [100, 20]]
    b = batch_simulate(G, (0.0, 0.0), np.zeros((50, 2)) + 0.1)
    assert b.diverged.tolist() == [False, True, False]
    k = b.diverged_at[1]
    assert np.isnan(b.q[1, k:]).all() and np.isfinite(b.q[1, :k]).all()
    assert np.isfinite(b.q[[0, 2]]).all()


@pytest.mark.parametrize("bad", [np.zeros((2, 3)), -np.ones((1, 3, 2)), np.full((1, 3, 2), np.nan)])
def test_batch_rejects_bad_gains(bad):
    with pytest.raises(ShapeError):
        batch_simulate(bad, (0, 0), np.zeros((3, 2)))


def test_batch_runs_without_numba_with_the_same_numbers():
    """The pure-Python fallback (TWOLINK_NO_NUMBA=1) gives the compiled results."""
    code = (
        "import json, numpy as np; from twolink._core import HAVE_NUMBA; from twolink.batch import _batch_simulate as batch_simulate; "
        "b = batch_simulate(np.array([[[150, 30], [2, 1], [0.1, 0.01]]] * 2, float), (0.2, 0.4), np.full((5, 2), 0.3)); "
        "print(json.dumps([HAVE_NUMBA, b.q[1].tolist()]))"
    )
    env = dict(os.environ, TWOLINK_NO_NUMBA="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    have, q = json.loads(out)
    assert have is False
    b = batch_simulate(np.array([[[150, 30], [2, 1], [0.1, 0.01]]] * 2, float), (0.2, 0.4), np.full((5, 2), 0.3))
    np.testing.assert_allclose(q, b.q[1], rtol=0, atol=1e-12)


# ---------------------------------------------------------------- the step experiment


def test_pulse_reference_integrates_to_the_step():
    ref = pulse_reference(30, 1, math.radians(1.0), 0.01)
    assert ref.sum(axis=0)[0] * 0.01 == pytest.approx(math.radians(1.0)) and ref[:, 1].sum() == 0
    with pytest.raises(ParameterError):
        pulse_reference(0, 1, 1.0, 0.01)


@pytest.mark.parametrize("joint", [1, 2])
def test_p_only_step_moves_the_joint_by_kp_over_kp_plus_friction(joint):
    J = float(effective_inertia((0, 0), joint, "locked"))
    Kp = 0.3 * J / 0.01
    res, m = step_experiment(Kp, joint, other="locked", t_end=1.0)
    final = math.degrees(res.q[-1, joint - 1])
    assert final == pytest.approx(Kp / (Kp + 0.1), abs=2e-4)  # friction b = 0.1 takes the rest
    assert m.overshoot == 0.0  # 0 < z < 1: no overshoot
    assert m.steady_state_error == pytest.approx(0.1 / (Kp + 0.1), abs=2e-4)


def test_deadbeat_gain_kills_the_velocity_error_in_one_period():
    J = float(effective_inertia((0, 0), 1, "locked"))
    res, _ = step_experiment(J / 0.01, 1, other="locked", t_end=0.1)
    w_ref = math.radians(1.0) / 0.01
    # at the end of the pulse period the joint moves at the commanded speed (z = 0), up to friction
    assert res.qd[10, 0] == pytest.approx(w_ref, rel=2e-3)
    # one period later it is back at rest
    assert abs(res.qd[20, 0]) < 2e-3 * w_ref


def test_step_experiment_reports_divergence_and_summary_matches_metrics():
    res, m = step_experiment(5000.0, 1, t_end=1.0)
    assert m is None and res.t.size < 1001
    assert "unstable" in step_summary(5000.0, t_end=1.0)
    _, m = step_experiment(177.0, 1)
    assert step_summary(177.0) == "Kp1 = 177 N m s/rad, hold 10 ms: " + m.summary()


# ---------------------------------------------------------------- the ultimate gain


@pytest.mark.parametrize("joint,other,expected", [(1, "free", 354), (2, "free", 46), (1, "locked", 598), (2, "locked", 78)])
@pytest.mark.parametrize("hold", [0.01, 0.02])
def test_swept_ku_matches_2j_over_t(joint, other, expected, hold):
    guess = expected * 0.01 / hold
    s = ku_sweep(np.linspace(0.5 * guess, 1.5 * guess, 201), joint, other=other, hold=hold)
    assert s.Ku == pytest.approx(s.Ku_pred, rel=5e-3)
    assert s.Ku == pytest.approx(guess, rel=0.01)
    assert s.Tu == pytest.approx(2 * hold, rel=0.01)


def test_ku_depends_on_the_hold_not_on_the_pid_period():
    kp = np.linspace(250, 450, 201)
    a = ku_sweep(kp, 1, dt=1e-3)
    b = ku_sweep(kp, 1, dt=2e-3)  # the sheet's 2 ms PID loop, same 10 ms hold
    assert b.Ku == pytest.approx(a.Ku, rel=2e-3)


def test_ku_moves_with_the_pose():
    s = ku_sweep(np.linspace(350, 450, 101), 1, q0=(0.0, math.pi / 2))
    assert s.Ku == pytest.approx(400.0, rel=5e-3)  # J1 = 2 - 0.2308 cos^2 q2 = 2 at q2 = 90 deg
    assert s.Ku_pred == pytest.approx(predicted_ultimate(2.0, 0.01, 0.1)[0])


def _zoh_ultimate(p, joint, hold):
    """Ku of the linearised arm at q = (0, 0), derived apart from the simulator: A w' = tau - b w between samples,
    tau = -Kp w_joint held for T, so w_{n+1} = (Phi - Gamma Kp e e^T) w_n with Phi = exp(-A^-1 b T) and
    Gamma = (A / b)(I - Phi) A^-1; Ku is the smallest Kp whose map has an eigenvalue on the unit circle."""
    from scipy.linalg import expm
    from scipy.optimize import brentq

    from twolink.dynamics import mass_matrix

    A = mass_matrix((0.0, 0.0), p)
    Phi = expm(-np.linalg.solve(A, np.eye(2)) * p.friction * hold)
    Gamma = A @ (np.eye(2) - Phi) @ np.linalg.inv(A) / p.friction
    e = np.eye(2)[joint - 1]

    def rho(kp):
        return np.abs(np.linalg.eigvals(Phi - kp * np.outer(Gamma @ e, e))).max() - 1.0

    J = float(effective_inertia((0.0, 0.0), joint, "free", p))
    return brentq(rho, 0.5 * J / hold, 100 * J / hold, xtol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_a_free_joint_held_by_its_friction_moves_ku_off_eq_ku(seed):
    """On a light arm with a slow hold the free joint's friction drags it along (J/b below T): the sweep's Ku follows the
    exact sampled map, far from 2 J_eff / T, and between the free and the locked joint's value (Task 2's hidden arms)."""
    from instructor.hidden.arms import damped_arm

    p, hold = damped_arm(np.random.default_rng(seed))
    for joint in (1, 2):
        free, locked = (float(effective_inertia((0.0, 0.0), joint, o, p)) for o in ("free", "locked"))
        s = ku_sweep(np.linspace(1.0, 6.0, 1001) * 2 * free / hold, joint, hold=hold, params=p)
        assert s.Ku == pytest.approx(_zoh_ultimate(p, joint, hold), rel=2e-3)
        assert 1.1 * 2 * free / hold < s.Ku
        assert s.Tu == pytest.approx(2 * hold, rel=0.01)
        if joint == 1:
            assert s.Ku < 2 * locked / hold


def test_no_crossing_gives_nan():
    s = ku_sweep(np.linspace(10, 100, 10), 1)
    assert math.isnan(s.Ku) and math.isnan(s.Tu)


def test_joint_tracking_metrics_against_a_direct_computation():
    q0 = np.radians([30.0, 75.0])
    from twolink.trajectory import JOINT_TRAJECTORY

    res = simulate(q0, 1.0, controller=JointPID(REPORT_GAINS_WITH_G), reference=JOINT_TRAJECTORY)
    m = joint_tracking_metrics(res)
    e = np.degrees(res.q_ref - res.q)
    assert m["max_error_deg"][1] == np.max(np.abs(e[:, 1]))
    assert m["rms_error_deg"][0] == pytest.approx(np.sqrt(np.mean(e[:, 0] ** 2)))
    with pytest.raises(ParameterError):
        joint_tracking_metrics(simulate(q0, 0.1))


def test_chapter2_exercise_solutions_agree_with_simulation():
    """The formula answers of exercises 2.1-2.3 against independent simulated experiments."""
    from twolink.exercises._base import _REGISTRY
    from twolink.exercises.ch2 import _ch2_model_free_error

    # 2.2: the swept Ku of joint 1 with joint 2 locked at q2 = 90 deg matches 2 a11 / T
    sweep = ku_sweep(np.linspace(400.0, 560.0, 81), 1, other="locked", q0=(0.0, np.pi / 2))
    assert sweep.Ku == pytest.approx(_REGISTRY["2.2"].expected(RobotParams()), rel=0.01)
    # 2.1: the deadbeat gain (joint 2 at q2 = 90 deg) is where the 1 deg step starts to overshoot
    kd, q0 = _REGISTRY["2.1"].expected(RobotParams()), (0.0, np.pi / 2)
    assert step_experiment(0.98 * kd, joint=2, q0=q0)[1].overshoot == 0.0
    assert step_experiment(1.05 * kd, joint=2, q0=q0)[1].overshoot > 1.0
    # 2.3: just below the answer the model-free run misses 1 deg, just above it meets it
    w = _REGISTRY["2.3"].expected(RobotParams())
    assert _ch2_model_free_error(RobotParams(), w - 0.3) > 1.0 > _ch2_model_free_error(RobotParams(), w + 0.3)


def test_fallback_agrees_at_the_joint_limits_and_with_one_start_per_run():
    """Compiled and pure Python agree where the clamp and the anti-windup act, with one start per run."""
    code = (
        "import json, numpy as np; from twolink.batch import _batch_simulate as batch_simulate; "
        "ref = np.r_[np.full((40, 2), 0.8), np.full((40, 2), -0.8)]; "
        "b = batch_simulate(np.array([[[150, 30], [900, 150], [0, 0]]] * 2, float), [(0.9, 1.3), (-0.9, -1.3)], ref, "
        "joint_limits=True); print(json.dumps(b.q.tolist()))"
    )
    env = dict(os.environ, TWOLINK_NO_NUMBA="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    ref = np.r_[np.full((40, 2), 0.8), np.full((40, 2), -0.8)]
    G = np.array([[[150, 30], [900, 150], [0, 0]]] * 2, float)
    b = batch_simulate(G, [(0.9, 1.3), (-0.9, -1.3)], ref, joint_limits=True)
    np.testing.assert_allclose(json.loads(out), b.q, rtol=0, atol=1e-12)
    assert np.isclose(b.q[0, :, 0].max(), np.pi / 3)  # clamped
    with pytest.raises(ShapeError, match="one row per run"):
        batch_simulate(G, np.zeros((3, 2)), ref)
