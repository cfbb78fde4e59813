"""Tuning helpers of twolink.control: step metrics, Ku/Tu detection, tuning rules, the sampled-loop prediction."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twolink import _core
from twolink.batch import _find_ultimate_gain as find_ultimate_gain
from twolink.batch import _oscillation_period as oscillation_period
from twolink.batch import _step_metrics as step_metrics
from twolink.batch import oscillation_growth
from twolink.control import (
    _tuning_table,
    effective_inertia,
    pd_position_gains,
    predicted_growth,
    predicted_ultimate,
)
from twolink.dynamics import forward_dynamics, gravity, mass_matrix
from twolink.errors import ParameterError, TwolinkError
from twolink.gains import REPORT_GAINS_MODEL_FREE, REPORT_GAINS_WITH_G, JointPID, PIDGains, original_code_gains
from twolink.params import RobotParams
from twolink.sim import simulate
from twolink.trajectory import JOINT_TRAJECTORY

# ---------------------------------------------------------------- step metrics


def test_first_order_step_metrics_match_closed_form():
    tau = 0.05
    t = np.linspace(0, 1, 100001)
    m = step_metrics(t, 2.0 * (1 - np.exp(-t / tau)), target=2.0)
    assert m.rise_time == pytest.approx(tau * math.log(9), abs=2e-5)
    assert m.settling_2 == pytest.approx(tau * math.log(50), abs=2e-5)
    assert m.settling_5 == pytest.approx(tau * math.log(20), abs=2e-5)
    assert m.overshoot == 0.0
    assert abs(m.steady_state_error) < 1e-6
    assert m.step == 2.0


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7])
def test_second_order_overshoot_matches_closed_form(zeta):
    wn = 40.0
    t = np.linspace(0, 3, 300001)
    wd = wn * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    m = step_metrics(t, y, target=1.0)
    assert m.overshoot == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    # the envelope bound: settled (2 %) no later than ln(50 / sqrt(1 - zeta^2)) / (zeta wn)
    assert m.settling_2 <= math.log(50 / math.sqrt(1 - zeta**2)) / (zeta * wn) + 1e-4


def test_step_metrics_offset_start_negative_step_and_steady_state_error():
    t = np.linspace(0, 2, 2001)
    y = 5.0 - 0.9 * (1 - np.exp(-t / 0.1))  # from 5 towards 4.1, commanded 4.0
    m = step_metrics(t, y, target=4.0)
    assert m.step == -1.0
    assert m.steady_state_error == pytest.approx(-0.1, abs=1e-6)
    assert math.isnan(m.settling_2) and math.isnan(m.settling_5)  # never within 2 % / 5 % of the target
    assert math.isnan(m.rise_time)  # 90 % of the step (4.1) is only approached


def test_step_metrics_t_step_shifts_times():
    t = np.linspace(0, 1, 10001)
    y = np.where(t < 0.2, 0.0, 1 - np.exp(-(t - 0.2) / 0.05))
    m = step_metrics(t, y, target=1.0, t_step=0.2)
    assert m.settling_2 == pytest.approx(0.05 * math.log(50), abs=2e-4)


@pytest.mark.parametrize(
    "args",
    [
        (np.arange(5.0), np.arange(4.0), 1.0),
        (np.arange(5.0), np.array([0, 1, np.nan, 1, 1.0]), 1.0),
        (np.arange(5.0), np.zeros(5), 0.0),
    ],
)
def test_step_metrics_rejects_bad_input(args):
    with pytest.raises(TwolinkError):
        step_metrics(*args)


def test_summary_reports_never():
    t = np.linspace(0, 1, 101)
    assert "never" in step_metrics(t, 0.5 * t, target=1.0).summary()


# ---------------------------------------------------------------- effective inertia and the sampled loop


@pytest.mark.parametrize("q2", [-1.5, -0.4, 0.0, 0.7, 1.5, 2.8])
def test_effective_inertia_is_the_torque_to_acceleration_ratio(q2):
    p = RobotParams(g=0.0, friction=0.0)
    q = np.array([0.3, q2])
    # free: only the tested joint gets torque, the other accelerates freely
    acc1 = forward_dynamics(q, np.zeros(2), np.array([1.0, 0.0]), p)
    acc2 = forward_dynamics(q, np.zeros(2), np.array([0.0, 1.0]), p)
    assert effective_inertia(q, 1, "free", p) == pytest.approx(1 / acc1[0], rel=1e-12)
    assert effective_inertia(q, 2, "free", p) == pytest.approx(1 / acc2[1], rel=1e-12)
    A = mass_matrix(q, p)
    assert effective_inertia(q, 1, "locked", p) == pytest.approx(A[0, 0])
    assert effective_inertia(q, 2, "locked", p) == pytest.approx(A[1, 1])
    # the closed form for the course's parameters: J1 = 2 - 0.2308 cos^2 q2
    assert effective_inertia(q, 1, "free") == pytest.approx(2.0 - 0.09 / 0.39 * math.cos(q2) ** 2, rel=1e-12)


def test_effective_inertia_rejects_bad_joint():
    with pytest.raises(ParameterError):
        effective_inertia((0, 0), 3)
    with pytest.raises(ParameterError):
        effective_inertia((0, 0), 1, "held")


@given(st.floats(0.05, 5.0), st.floats(1e-3, 5e-2), st.floats(1e-4, 1.0))
def test_predicted_ultimate_puts_the_pole_at_minus_one(J, T, b):
    Ku, Tu = predicted_ultimate(J, T, friction=b)
    a = math.exp(-b * T / J)
    assert a - Ku / b * (1 - a) == pytest.approx(-1.0, abs=1e-9)
    assert Tu == 2 * T
    assert abs(Ku - 2 * J / T) <= b * (1 + 1e-6)  # friction moves Ku by less than b


def test_predicted_values_of_the_notes():
    # NOTES section 4: Ku1 ~ 354, Ku2 ~ 46 (free); ~ 600 and 78 locked, at 10 ms
    assert predicted_ultimate(effective_inertia((0, 0), 1), 0.01)[0] == pytest.approx(353.8, abs=0.1)
    assert predicted_ultimate(effective_inertia((0, 0), 2), 0.01)[0] == pytest.approx(46.15, abs=0.05)
    assert predicted_ultimate(effective_inertia((0, 0), 1, "locked"), 0.01)[0] == pytest.approx(598.0)
    assert predicted_ultimate(effective_inertia((0, 0), 2, "locked"), 0.01)[0] == pytest.approx(78.0)
    with pytest.raises(ParameterError):
        predicted_ultimate(-1.0, 0.01)


def test_predicted_growth_zero_at_ku_and_deadbeat():
    g = predicted_growth([1.0, 2.0, 3.0], 0.01, 0.01)
    assert g[0] == -math.inf and g[1] == pytest.approx(0.0, abs=1e-12) and g[2] > 0


# ---------------------------------------------------------------- growth, period, Ku detection


@given(st.floats(-10, 10), st.floats(40, 200), st.floats(-5, 5))
@settings(max_examples=30, deadline=None)
def test_growth_and_period_of_a_drifting_exponential_sine(rate, freq, drift):
    t = np.arange(0, 0.5, 1e-4)
    x = drift * t + np.exp(rate * t) * np.sin(2 * np.pi * freq * t + 0.3)
    assert oscillation_growth(t, x) == pytest.approx(rate, abs=0.05 * abs(rate) + 1.0)
    assert oscillation_period(t, x) == pytest.approx(1 / freq, rel=0.03)


def test_growth_of_non_finite_run_is_infinite_and_period_nan_without_oscillation():
    t = np.arange(0, 0.1, 1e-3)
    x = np.sin(300 * t)
    x[50] = np.nan
    assert oscillation_growth(t, x) == math.inf
    assert math.isnan(oscillation_period(t, 2 * t + 1))
    with pytest.raises(ParameterError):
        oscillation_growth(t[:5], t[:5])


def test_find_ultimate_gain_interpolates_first_upward_crossing():
    assert find_ultimate_gain([1, 2, 3, 4, 5], [-3, -1, 1, -1, 1]) == 2.5
    assert find_ultimate_gain([1, 2, 3], [-1, math.inf, math.inf]) == 2.0
    assert math.isnan(find_ultimate_gain([1, 2, 3], [-3, -2, -1]))
    with pytest.raises(ParameterError):
        find_ultimate_gain([1, 1, 2], [0, 0, 0])


# ---------------------------------------------------------------- tuning rules


def tuning_rule(rule, Ku, Tu):
    """``(Kp, Ki, Kd)`` of one rule, through _tuning_table (both joints alike)."""
    g = _tuning_table(Ku, Tu)[rule]
    assert g.Kp[0] == g.Kp[1] and g.Ki[0] == g.Ki[1] and g.Kd[0] == g.Kd[1]
    return g.Kp[0], g.Ki[0], g.Kd[0]


def test_rule_table_matches_the_published_constants():
    Ku, Tu = 100.0, 0.1
    expected = {  # (Kp, Ti, Td) as tabulated (sources: the comment on control._TUNING_RULES), see NOTES section 4
        "ZN P": (50.0, math.inf, 0.0),
        "ZN PI": (45.0, Tu / 1.2, 0.0),
        "ZN PID": (60.0, Tu / 2, Tu / 8),
        "ZN no overshoot": (20.0, Tu / 2, Tu / 3),
        "Tyreus-Luyben PI": (Ku / 3.2, 2.2 * Tu, 0.0),
        "Tyreus-Luyben PID": (Ku / 2.2, 2.2 * Tu, Tu / 6.3),
    }
    assert set(expected) == set(_tuning_table(1.0, 1.0))
    for rule, (kp, ti, td) in expected.items():
        Kp, Ki, Kd = tuning_rule(rule, Ku, Tu)
        assert Kp == pytest.approx(kp)
        assert Ki == pytest.approx(0.0 if math.isinf(ti) else kp / ti)
        assert Kd == pytest.approx(kp * td)


@given(st.floats(1, 1e3), st.floats(1e-3, 1.0), st.floats(1.1, 10))
def test_rules_scale_kp_with_ku_and_times_with_tu(Ku, Tu, s):
    for rule in _tuning_table(1.0, 1.0):
        kp, ki, kd = tuning_rule(rule, Ku, Tu)
        kp2, ki2, kd2 = tuning_rule(rule, s * Ku, Tu)
        kp3, ki3, kd3 = tuning_rule(rule, Ku, s * Tu)
        assert kp2 == pytest.approx(s * kp) and kp3 == pytest.approx(kp)
        assert ki3 == pytest.approx(ki / s) and kd3 == pytest.approx(kd * s)


def test_report_kp_is_the_p_rule_of_its_ku():
    assert _tuning_table((400, 75), (0.02, 0.02))["ZN P"].Kp == REPORT_GAINS_WITH_G.Kp
    with pytest.raises(ParameterError, match="Ku and Tu must be finite and > 0"):
        _tuning_table(0.0, 1.0)


# ---------------------------------------------------------------- the original code's "integral"


def _original_code_run(gains: PIDGains, gc: bool, t_end=5.0, dt=1e-3, n_sub=10):
    """An independent port of the original loop: its integral sums the derivative of the error times dt."""
    P = RobotParams().as_array()
    G = gains.as_array()
    q = np.radians([30.0, 75.0])
    w = np.zeros(2)
    t = np.arange(round(t_end / dt) + 1) * dt
    _, qd_ref = JOINT_TRAJECTORY(t)
    integ, eprev = np.zeros(2), None
    tau = np.zeros(2)
    out = [q.copy()]
    for k in range(t.size - 1):
        r = qd_ref[(k // n_sub) * n_sub]
        e = r - w
        eprev = e if eprev is None else eprev
        d = (e - eprev) / dt
        integ = integ + d * dt  # the bug
        eprev = e
        if k % n_sub == 0:
            tau = G[0] * e + G[1] * integ + G[2] * d + (gravity(q) if gc else 0.0)
        q1, q2, w1, w2 = _core.rk4(P, q[0], q[1], w[0], w[1], tau[0], tau[1], dt, False, False)
        q, w = np.array([q1, q2]), np.array([w1, w2])
        out.append(q.copy())
    return np.array(out)


@pytest.mark.parametrize("gains,gc", [(REPORT_GAINS_MODEL_FREE, False), (REPORT_GAINS_WITH_G, True)])
def test_original_code_gains_reproduce_the_buggy_integral(gains, gc):
    q_orig = _original_code_run(gains, gc, t_end=1.0)
    res = simulate(
        np.radians([30.0, 75.0]),
        1.0,
        controller=JointPID(original_code_gains(gains), gravity_compensation=gc),
        reference=JOINT_TRAJECTORY,
    )
    assert np.abs(res.q - q_orig).max() < 1e-9


# ---------------------------------------------------------------- a tuning from the arm


def test_pd_position_gains_give_a_critically_damped_position_loop():
    # joint 2 with joint 1 locked sees J = a22; with a 1 ms hold the loop is nearly continuous
    J = float(effective_inertia((0, 0), 2, "locked"))
    wn = 15.0
    g = pd_position_gains((1.0, J), wn)
    assert g.Kp[1] == pytest.approx(2 * wn * J) and g.Ki[1] == pytest.approx(wn**2 * J)
    from twolink.batch import step_experiment

    res, m = step_experiment(g.Kp[1], joint=2, Ki=g.Ki[1], other="locked", hold=1e-3, t_end=1.0)
    # after the 1 ms reference pulse the error obeys J e'' + Kp e' + Ki e = 0 (plus friction 0.1):
    # critically damped, e = (e0 + (de0 + wn e0) s) exp(-wn s), s = t - 1 ms
    e = np.degrees(res.q_ref[:, 1] - res.q[:, 1])
    de = -np.degrees(res.qd[:, 1])
    s = res.t[1:] - res.t[1]
    e_model = (e[1] + (de[1] + wn * e[1]) * s) * np.exp(-wn * s)
    assert np.abs(e[1:] - e_model).max() < 0.02 * np.abs(e).max()
    assert abs(m.steady_state_error) < 1e-3
    with pytest.raises(ParameterError):
        pd_position_gains((1, 1), omega=-1.0)


def test_anti_windup_at_the_joint_limit():
    """Driven onto its limit, a joint's integral stops; it leaves the limit as soon as the reference turns back."""
    from twolink.sim import simulate

    g = PIDGains(Kp=(150.0, 25.0), Ki=(1500.0, 250.0))
    up, down = 0.6, -0.6  # rad/s on joint 2, from 75 deg: at the 90 deg limit after about 0.44 s

    def ref(t):
        qd = np.zeros((t.size, 2))
        qd[:, 1] = np.where(t < 1.5, up, down)
        q = np.zeros((t.size, 2))
        q[:, 1] = np.radians(75.0) + np.where(t < 1.5, up * t, up * 1.5 + down * (t - 1.5))
        return q, qd

    res = simulate(np.radians([0.0, 75.0]), 2.5, controller=JointPID(g), reference=ref, joint_limits=True)
    q2, hi = res.q[:, 1], np.pi / 2
    at_limit = np.flatnonzero(np.isclose(q2, hi, atol=1e-12))
    assert at_limit.size and res.t[at_limit[0]] < 0.6 and res.t[at_limit[-1]] >= 1.45
    # while clamped the torque stays bounded: the integral does not grow (without anti-windup it would
    # add Ki * up * (1.5 - 0.45) s = 250 * 0.63 = 157 N m by the end of the clamp)
    clamped = (res.t > 0.7) & (res.t < 1.5)
    assert np.ptp(res.tau[clamped, 1]) < 1.0
    # the reference turns back at 1.5 s: the joint leaves the limit within two robot periods
    left = res.t[(res.t > 1.5) & (q2 < hi - 1e-6)]
    assert left.size and left[0] - 1.5 <= 0.02
