"""Chapter 3's exercise answers against independent derivations (simulation, finite differences, geometry)."""

from __future__ import annotations

import numpy as np

from instructor.solutions import SOLUTIONS, WRONG
from twolink import RobotParams
from twolink.batch import oscillation_growth
from twolink.exercises._base import _REGISTRY
from twolink.gains import REPORT_GAINS_WITH_G, JointPID, PIDGains
from twolink.kinematics import fk, within_limits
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
    s = SOLUTIONS["3.5"]()
    assert 0.05 < s < 1.0
    q = np.stack([np.zeros(91), np.radians(np.linspace(0.0, 90.0, 91))], -1)
    worst = q[int(np.argmax(loop_spectral_radius(q, _scaled(1.05 * s))))]
    assert _simulated_growth(_scaled(1.05 * s), worst) > 1.0  # just above the factor: a pose grows
    assert _simulated_growth(_scaled(0.95 * s), worst) < 1.0  # just below: the same pose decays


def test_poses_of_3_1_and_3_2_reach_their_points():
    p = RobotParams()
    q = np.radians(SOLUTIONS["3.1"]())
    assert np.allclose(fk(q, p), (0.2, 1.3), atol=1e-12) and bool(within_limits(q, p))
    assert not bool(within_limits(np.radians(WRONG["3.1"]()), p))
    q_other, q0 = np.radians(SOLUTIONS["3.2"]()), np.radians([-20.0, -50.0])
    assert np.allclose(fk(q_other, p), fk(q0, p), atol=1e-12) and q_other[1] > 0 > q0[1]


def test_elbow_below_puts_the_elbow_below_the_line_and_reaches_the_target():
    ex = _REGISTRY["3.6"]
    rng = np.random.default_rng(3)
    sol = SOLUTIONS["3.6"]()
    for _ in range(100):
        x, y, p = ex.cases(rng)
        q = sol(x, y, p)
        assert np.allclose(fk(q, p), (x, y), atol=1e-9)
        elbow = p.L1 * np.array([np.cos(q[0]), np.sin(q[0])])
        assert elbow[1] < y / x * elbow[0]


def test_jacobian_of_a_point_on_link_2_against_central_differences():
    ex = _REGISTRY["3.7"]
    rng, h = np.random.default_rng(4), 1e-6
    jac = SOLUTIONS["3.7"]()

    def point(q, s, p):
        return np.array([p.L1 * np.cos(q[0]) + s * np.cos(q[0] + q[1]), p.L1 * np.sin(q[0]) + s * np.sin(q[0] + q[1])])

    for _ in range(50):
        q, s, p = ex.cases(rng)
        fd = np.stack([(point(q + h * e, s, p) - point(q - h * e, s, p)) / (2 * h) for e in np.eye(2)], -1)
        assert np.allclose(jac(q, s, p), fd, atol=1e-8)


def test_3_1_nan_only_where_no_pose_exists():
    """[nan, nan] is the answer only on an arm whose limits cannot reach the point (``make test-arms`` has three):
    on the course's arm, where a pose exists, it fails, and so does half a nan."""
    from twolink.exercises import verdict

    assert verdict("3.1", [np.nan, np.nan]) is not None
    assert verdict("3.1", [np.nan, 60.0]) is not None
