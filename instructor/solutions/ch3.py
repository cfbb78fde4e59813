"""Chapter 3: solutions and wrong answers."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from twolink import RobotParams
from twolink.gains import REPORT_GAINS_WITH_G, PIDGains
from twolink.kinematics import ik_trajectory
from twolink.stability import loop_spectral_radius
from twolink.trajectory import TRAJECTORY_B

P = RobotParams()


def ik_both(x, y, p):
    D = (x**2 + y**2 - p.L1**2 - p.L2**2) / (2 * p.L1 * p.L2)
    sols = []
    for q2 in (np.arccos(np.clip(D, -1.0, 1.0)), -np.arccos(np.clip(D, -1.0, 1.0))):
        q1 = np.arctan2(y, x) - np.arctan2(p.L2 * np.sin(q2), p.L1 + p.L2 * np.cos(q2))
        q1 = np.pi - (np.pi - q1) % (2 * np.pi)  # wrap into (-pi, pi]
        sols.append(np.array([q1, q2]))
    return sols


def in_limits(q, p):
    return bool(np.all((q >= p.limits[:, 0] - 1e-9) & (q <= p.limits[:, 1] + 1e-9)))


def pose_reaching(x=0.2, y=1.3, ok=True):
    for q in ik_both(x, y, P):
        if in_limits(q, P) == ok:
            return np.degrees(q)
    return [np.nan, np.nan]  # no pose within the limits (an arm other than the course's)


def other_branch():
    q = np.radians([-20.0, -50.0])
    x = P.L1 * np.cos(q[0]) + P.L2 * np.cos(q[0] + q[1])
    y = P.L1 * np.sin(q[0]) + P.L2 * np.sin(q[0] + q[1])
    down, up = ik_both(x, y, P)
    return np.degrees(down if q[1] < 0 else up)


def dead_zone_wide():
    return np.sqrt(P.L1**2 + P.L2**2 + 2 * P.L1 * P.L2 * np.cos(np.radians(120.0)))


def time_out_of_reach():
    tt = np.linspace(0.0, 5.0, 500_001)
    xy = TRAJECTORY_B.evaluate(tt)[0]
    _, valid = ik_trajectory(xy[:, 0], xy[:, 1], P, "down")
    return float((~valid).mean() * 5.0)


def stable_factor(all_three=True):
    q = np.stack([np.zeros(181), np.radians(np.linspace(0.0, 90.0, 181))], -1)
    g = REPORT_GAINS_WITH_G

    def worst(s):
        k = s if all_three else 1.0
        scaled = PIDGains(Kp=tuple(s * np.asarray(g.Kp)), Ki=tuple(k * np.asarray(g.Ki)), Kd=tuple(k * np.asarray(g.Kd)))
        return float(loop_spectral_radius(q, scaled, P).max()) - 1.0

    hi = 1.0
    while worst(hi) < 0:
        hi *= 2.0
    return brentq(worst, 0.05, hi, xtol=1e-6)


def ik_elbow_below(x, y, p):
    for q in ik_both(x, y, p):
        ex, ey = p.L1 * np.cos(q[0]), p.L1 * np.sin(q[0])
        if ey < y / x * ex:  # below the line y = (y/x) X through the base and the target
            return q
    return q


def jac_point(q, s, p, first_column_L2=False):
    q1, q2 = q
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
    a = p.L2 if first_column_L2 else s
    return np.array([[-p.L1 * s1 - a * s12, -s * s12], [p.L1 * c1 + a * c12, s * c12]])


SOLUTIONS = {
    "3.1": pose_reaching,
    "3.2": other_branch,
    "3.3": dead_zone_wide,
    "3.4": time_out_of_reach,
    "3.5": stable_factor,
    "3.6": lambda: ik_elbow_below,
    "3.7": lambda: jac_point,
}
WRONG = {
    "3.1": lambda: pose_reaching(ok=False),
    "3.2": lambda: [-20.0, 50.0],
    "3.3": lambda: float(np.hypot(P.L1, P.L2)),
    "3.4": lambda: 0.51,
    "3.5": lambda: stable_factor(False),
    "3.6": lambda: lambda x, y, p: ik_both(x, y, p)[0],
    "3.7": lambda: lambda q, s, p: jac_point(q, s, p, first_column_L2=True),
}
