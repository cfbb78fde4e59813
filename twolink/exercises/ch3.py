"""Exercises of Chapter 3 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

from dataclasses import replace as _replace

import numpy as np

from ._base import Exercise, register


def _course():
    from ..params import RobotParams

    return RobotParams()


def _reachable_target(rng: np.random.Generator) -> tuple:
    """A random target strictly inside the annulus of the current arm, all around the base, with the arm."""
    p = _course()
    lo, hi = abs(p.L1 - p.L2), p.L1 + p.L2
    r = rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
    a = rng.uniform(-np.pi, np.pi)
    return float(r * np.cos(a)), float(r * np.sin(a)), p


def _ik_both_reference():
    from ..kinematics import ik

    def ik_both(x, y, p):
        return ik(x, y, p, elbow="down"), ik(x, y, p, elbow="up")

    return ik_both


def _ik_both_report():
    """The report's eq. 23 (arctan and arcsin): right for x > 0 only."""

    def ik_both(x, y, p):
        D = (x**2 + y**2 - p.L1**2 - p.L2**2) / (2 * p.L1 * p.L2)
        q2 = np.arccos(np.clip(D, -1.0, 1.0))
        alpha = np.arcsin(p.L2 * np.sin(abs(np.pi - q2)) / np.hypot(x, y))
        beta = np.arctan(y / x)
        return np.array([beta - alpha, q2]), np.array([beta + alpha, -q2])

    return ik_both


def _random_pose(rng: np.random.Generator) -> tuple:
    return rng.uniform(-np.pi, np.pi, 2), _course()


def _jacobian_reference():
    from ..kinematics import jacobian

    return lambda q, p: jacobian(q, p)


def _jacobian_rc2():
    """The report's eq. 26 slip: rc2 where L2 belongs."""

    def jac(q, p):
        q1, q2 = q
        s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
        return np.array([[-p.L1 * s1 - p.rc2 * s12, -p.rc2 * s12], [p.L1 * c1 + p.rc2 * c12, p.rc2 * c12]])

    return jac


def _ch3_reachable():
    from ..kinematics import reachable

    return bool(reachable(0.2, 1.3))


def _ch3_branch():
    from ..kinematics import fk, ik

    q = np.radians([-20.0, -50.0])
    return next(b for b in ("down", "up") if np.allclose(ik(*fk(q), elbow=b), q))


def _ch3_dead_zone_wide():
    from ..kinematics import workspace_boundary

    wide = _replace(_course(), q2_limits=(-np.radians(120.0), np.radians(120.0)))
    return float(np.hypot(*workspace_boundary(wide).T).min())


def _ch3_time_out_of_reach():
    from ..reference import JointReference
    from ..trajectory import TRAJECTORY_B

    ref = JointReference(TRAJECTORY_B)
    t0, tf = ref.trajectory.t_start, ref.trajectory.t_end
    out, left = 0.0, t0 if not bool(ref.valid(t0)) else None  # `left`: when the target last went out of reach
    for tc, d in ref.crossings:
        if d > 0:  # entering
            out, left = out + (tc - left), None
        else:
            left = tc
    if left is not None:
        out += tf - left
    return float(out)


def _stable_factor(scale_all: bool) -> float:
    """Largest s with the report's gains times s (all three, or Kp only) keeping rho < 1 for q1 = 0, 0 <= q2 <= 90 deg."""
    from scipy.optimize import brentq

    from ..gains import REPORT_GAINS_WITH_G, PIDGains
    from ..stability import loop_spectral_radius

    g = REPORT_GAINS_WITH_G
    q = np.stack([np.zeros(181), np.radians(np.linspace(0.0, 90.0, 181))], -1)

    def worst(s):
        k = s if scale_all else 1.0
        gains = PIDGains(Kp=tuple(s * np.asarray(g.Kp)), Ki=tuple(k * np.asarray(g.Ki)), Kd=tuple(k * np.asarray(g.Kd)))
        return float(loop_spectral_radius(q, gains, _course()).max()) - 1.0

    hi = 1.0
    while worst(hi) < 0.0:  # stable at the report's gains (another arm): widen the bracket
        hi *= 2.0
    return float(brentq(worst, 0.05, hi, xtol=1e-6))


register(
    Exercise(
        "3.1",
        "is (0.2, 1.3) m reachable under the joint limits?",
        _ch3_reachable,
        hint="A polar angle beyond 60 deg is not the end: the bent elbow lets link 2 reach past the q1 = 60 deg ray. Answer True or False.",
        wrong=lambda: not _ch3_reachable(),
    )
)
register(
    Exercise(
        "3.2",
        'IK branch of the pose q = (-20, -50) deg, "down" or "up"',
        _ch3_branch,
        hint='The "down" branch is q2 = +arccos D >= 0, the "up" branch q2 = -arccos D <= 0. Answer "down" or "up".',
        wrong=lambda: "down",
    )
)
register(
    Exercise(
        "3.3",
        "closest approach to the base with |q2| <= 120 deg, in m",
        _ch3_dead_zone_wide,
        atol=1e-3,
        rtol=0.0,
        hint="The end-effector is nearest the base at the largest |q2|: r = sqrt(L1^2 + L2^2 + 2 L1 L2 cos q2).",
        wrong=lambda: float(np.hypot(_course().L1, _course().L2)),  # the dead zone of the 90 deg limit
    )
)
register(
    Exercise(
        "3.4",
        "total time trajectory B's target is out of reach of the elbow-down branch, in s",
        _ch3_time_out_of_reach,
        atol=0.01,
        rtol=0.0,
        hint="Add up every interval where the target is not valid: the start outside the q1 = 60 deg edge and the dip into the dead zone.",
        wrong=lambda: 0.51,  # only the start, forgetting the dead zone
    )
)
register(
    Exercise(
        "3.5",
        "largest factor s on all of the report's gains keeping rho < 1 for q1 = 0, 0 <= q2 <= 90 deg",
        lambda: _stable_factor(True),
        atol=2e-3,
        rtol=0.0,
        hint="Scale Kp, Ki and Kd together; loop_spectral_radius is vectorised over poses; find where max rho - 1 changes sign.",
        wrong=lambda: _stable_factor(False),  # scaling Kp only
    )
)
register(
    Exercise(
        "3.6",
        "ik_both(x, y, p): both elbow solutions",
        _ik_both_reference,
        atol=1e-9,
        rtol=0.0,
        hint="q2 = +-arccos D; q1 = atan2(y, x) - atan2(L2 sin q2, L1 + L2 cos q2), wrapped into (-pi, pi]. "
        "arctan(y/x) loses the quadrant for x < 0.",
        wrong=_ik_both_report,
        cases=_reachable_target,
        signature="ik_both(x, y, p) -> (q_down, q_up)",
    )
)
register(
    Exercise(
        "3.7",
        "jac(q, p): the 2x2 end-effector Jacobian",
        _jacobian_reference,
        atol=1e-9,
        rtol=0.0,
        hint="Column j is the derivative of (x, y) with respect to q_j; joint 2 moves only link 2, of length L2 (not rc2).",
        wrong=_jacobian_rc2,
        cases=_random_pose,
        signature="jac(q, p) -> (2, 2) array",
    )
)
