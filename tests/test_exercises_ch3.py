"""Chapter 3's exercise answers against independent derivations (simulation, finite differences, geometry)."""

from __future__ import annotations

import numpy as np

from twolink import RobotParams
from twolink.exercises import EXERCISES, solution
from twolink.gains import REPORT_GAINS_WITH_G, JointPID, PIDGains
from twolink.kinematics import fk
from twolink.response import oscillation_growth
from twolink.sim import simulate
from twolink.stability import loop_spectral_radius


def _scaled(s: float) -> PIDGains:
    g = REPORT_GAINS_WITH_G
    return PIDGains(Kp=tuple(s * np.asarray(g.Kp)), Ki=tuple(s * np.asarray(g.Ki)), Kd=tuple(s * np.asarray(g.Kd)))


def _simulated_growth(gains: PIDGains, q) -> float:
    """Growth per robot period of a 1e-6 rad/s nudge at rest at q, measured in the simulation."""
    res = simulate(q, 0.6, controller=JointPID(gains, gravity_compensation=True), qd0=(1e-6, 1e-6))
    return float(np.exp(oscillation_growth(res.t, res.qd[:, 1], t_start=0.2) * res.hold))


def test_stable_factor_is_where_the_simulated_loop_starts_to_grow():
    s = solution("3.5")
    assert 0.05 < s < 1.0
    q = np.stack([np.zeros(91), np.radians(np.linspace(0.0, 90.0, 91))], -1)
    worst = q[int(np.argmax(loop_spectral_radius(q, _scaled(1.05 * s))))]
    assert _simulated_growth(_scaled(1.05 * s), worst) > 1.0  # just above the factor: a pose grows
    assert _simulated_growth(_scaled(0.95 * s), worst) < 1.0  # just below: the same pose decays


def test_ik_both_reference_round_trips_and_the_report_form_fails_left_of_the_base():
    ex, p = EXERCISES["3.6"], RobotParams()
    rng = np.random.default_rng(3)
    ref, report = ex.solution(), ex.wrong()
    for _ in range(50):
        x, y, _ = ex.cases(rng)
        q_down, q_up = ref(x, y, p)
        assert q_down[1] >= 0 >= q_up[1]
        for q in (q_down, q_up):
            assert np.allclose(fk(q, p), (x, y), atol=1e-12)
        if x < -0.05:
            assert not np.allclose(np.asarray(report(x, y, p)), np.asarray((q_down, q_up)), atol=1e-6)


def test_jacobian_reference_against_central_differences():
    ex, p = EXERCISES["3.7"], RobotParams()
    rng, h = np.random.default_rng(4), 1e-6
    jac = ex.solution()
    for _ in range(50):
        q, _ = ex.cases(rng)
        fd = np.stack([(np.stack(fk(q + h * e, p)) - np.stack(fk(q - h * e, p))) / (2 * h) for e in np.eye(2)], -1)
        assert np.allclose(jac(q, p), fd, atol=1e-8)
