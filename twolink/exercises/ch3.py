"""Exercises of Chapter 3 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

from dataclasses import replace as _replace

import numpy as np

from . import Exercise, register


def _ch3_reachable():
    from ..kinematics import reachable

    return bool(reachable(0.2, 1.3))


def _ch3_branch():
    from ..kinematics import fk, ik

    q = np.radians([-20.0, -50.0])
    return next(b for b in ("down", "up") if np.allclose(ik(*fk(q), elbow=b), q))


def _ch3_dead_zone_wide():
    from ..kinematics import workspace_boundary
    from ..params import RobotParams

    wide = _replace(RobotParams(), q2_limits=(-np.radians(120.0), np.radians(120.0)))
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


def _ch3_stable_factor():
    from scipy.optimize import brentq

    from ..control import REPORT_GAINS_WITH_G, PIDGains, hold_spectral_radius

    q2 = np.radians(np.linspace(0.0, 90.0, 901))
    kp = np.asarray(REPORT_GAINS_WITH_G.Kp, dtype=float)

    def worst(s):
        return float(hold_spectral_radius(q2, PIDGains(Kp=tuple(s * kp)), hold=0.01).max()) - 1.0

    return float(brentq(worst, 0.05, 5.0, xtol=1e-10))


register(
    Exercise(
        "3.1",
        "is (0.2, 1.3) m reachable under the joint limits?",
        _ch3_reachable,
        hint="A polar angle beyond 60 deg is not the end: the bent elbow lets link 2 reach past the q1 = 60 deg ray. Answer True or False.",
        wrong=lambda: False,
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
        wrong=lambda: 1.166,  # sqrt(L1^2 + L2^2): the dead zone of the course's 90 deg limit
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
        "largest factor s with K_P = s (200, 37.5) stable for all 0 <= q2 <= 90 deg (10 ms hold)",
        _ch3_stable_factor,
        atol=2e-3,
        rtol=0.0,
        hint="Stable means T lambda < 2 for every eigenvalue lambda of A(q)^-1 K_P; the worst pose is the stretched arm.",
        wrong=lambda: 0.5 * _ch3_stable_factor(),  # T lambda < 1 instead of 2
    )
)
