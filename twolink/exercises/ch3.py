"""Exercises of Chapter 3 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import _core, kinematics, reference, stability
from ..gains import REPORT_GAINS_WITH_G, PIDGains
from ..kinematics import fk, ik, jacobian, within_limits, workspace_boundary
from ..params import RobotParams
from ..trajectory import TRAJECTORY_B
from ._base import arm, register


def _pose_reaching(p: RobotParams, x: float, y: float, inside: bool = True) -> np.ndarray:
    """The pose (deg) of the first branch of the arm p that reaches (x, y) within the joint limits (outside them if not
    ``inside``); nan, nan if none does."""
    for elbow in ("down", "up"):
        q = ik(x, y, p, elbow=elbow)
        if bool(within_limits(q, p)) == inside:
            return np.degrees(q)
    return np.full(2, np.nan)


def _other_pose(p: RobotParams) -> np.ndarray:
    """The pose (deg) of the elbow-down branch of the arm p that puts the end-effector where q = (-20, -50) deg does."""
    return np.degrees(ik(*fk(np.radians([-20.0, -50.0]), p), p, elbow="down"))


def _ch3_dead_zone_wide(p: RobotParams):
    wide = replace(p, q2_limits=(-np.radians(120.0), np.radians(120.0)))
    return float(np.hypot(*workspace_boundary(wide).T).min())


def _ch3_time_out_of_reach(p: RobotParams):
    ref = reference.JointReference(TRAJECTORY_B, params=p)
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


def _stable_factor(p: RobotParams, scale_all: bool = True) -> float:
    """Largest s with the report's gains times s (all three, or Kp only) keeping rho < 1 for q1 = 0, 0 <= q2 <= 90 deg."""
    from scipy.optimize import brentq

    g = REPORT_GAINS_WITH_G
    q = np.stack([np.zeros(181), np.radians(np.linspace(0.0, 90.0, 181))], -1)

    def worst(s):
        k = s if scale_all else 1.0
        gains = PIDGains(Kp=tuple(s * np.asarray(g.Kp)), Ki=tuple(k * np.asarray(g.Ki)), Kd=tuple(k * np.asarray(g.Kd)))
        return float(stability.loop_spectral_radius(q, gains, p).max()) - 1.0

    hi = 1.0
    while worst(hi) < 0.0:  # stable at the report's gains (another arm): widen the bracket
        hi *= 2.0
    return float(brentq(worst, 0.05, hi, xtol=1e-6))


def _target(rng: np.random.Generator) -> tuple:
    """A random target inside the annulus of a random arm, not near the y axis (where "below the line" is ill-posed)."""
    p = arm(rng)
    lo, hi = abs(p.L1 - p.L2), p.L1 + p.L2
    while True:
        r = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
        a = rng.uniform(-np.pi, np.pi)
        if abs(np.cos(a)) > 0.2:
            return float(r * np.cos(a)), float(r * np.sin(a)), p


def _elbow_below(x, y, p):
    """The IK solution whose elbow lies below the line through the base and (x, y)."""
    for elbow in ("down", "up"):
        q = ik(x, y, p, elbow=elbow)
        ex, ey = p.L1 * np.cos(q[0]), p.L1 * np.sin(q[0])
        if ey < y / x * ex:
            return q
    return q


def _point_case(rng):
    p = arm(rng)
    return rng.uniform(-np.pi, np.pi, 2), float(rng.uniform(0.0, p.L2)), p


def _jac_point(q, s, p):
    return np.array(_core.fk_jac(p.L1, s, float(q[0]), float(q[1]))[2:]).reshape(2, 2)


def _s_in_second_column_only(q, s, p):
    J = jacobian(q, p)
    J[:, 1] *= s / p.L2
    return J


register(
    "3.1",
    "the pose that reaches (0.2, 1.3) m within the joint limits",
    "[q1, q2] in deg ([nan, nan] if no pose within the limits reaches the point)",
    lambda p: _pose_reaching(p, 0.2, 1.3),
    atol=0.05,
    hint="Of the two branches of eq. (eq-ch3-ik), only one keeps q1 inside its limit here: compute both and test them.",
    mistakes=lambda p: {
        "that pose reaches the point, but q1 is outside its limit: the other branch": _pose_reaching(p, 0.2, 1.3, inside=False)
    },
)
register(
    "3.2",
    "the other branch's pose for the end-effector of q = (-20, -50) deg",
    "[q1, q2] in deg",
    _other_pose,
    atol=0.05,
    hint="First decide which branch q belongs to (the sign of q2), then solve eq. (eq-ch3-ik) for the same point with "
    "the other sign.",
    mistakes=lambda p: {
        "changing the sign of q2 alone moves the end-effector: q1 changes too": np.array([-20.0, 50.0]),
        "that is the pose you started from": np.array([-20.0, -50.0]),
    },
)
register(
    "3.3",
    "closest approach to the base with |q2| <= 120 deg",
    "one number in m",
    _ch3_dead_zone_wide,
    atol=1e-3,
    hint="The distance from the base to the end-effector depends only on q2 (a triangle with sides L1 and L2): "
    "at which allowed q2 is it smallest?",
    mistakes=lambda p: {"that is the dead zone of the 90 deg limit": float(np.hypot(p.L1, p.L2))},
)
register(
    "3.4",
    "total time trajectory B's target is out of reach of the elbow-down branch",
    "one number in s (2 decimals)",
    _ch3_time_out_of_reach,
    atol=0.01,
    hint="Add up every interval where the target is not valid: B starts outside, and it dips in somewhere else too.",
)
register(
    "3.5",
    "largest factor s on all of the report's gains keeping rho < 1 for q1 = 0, 0 <= q2 <= 90 deg",
    "one number (no unit, 3 decimals)",
    _stable_factor,
    atol=2e-3,
    hint="rho grows with s: find where the worst rho over the elbow angles crosses 1, scaling Kp, Ki and Kd together.",
    mistakes=lambda p: {"that scales Kp only; scale all three gains": _stable_factor(p, False)},
)
register(
    "3.6",
    "the IK solution with the elbow below the line through base and target",
    "ik_elbow_below(x, y, p) -> q, an array of 2 (rad), q1 in (-pi, pi]",
    lambda: _elbow_below,
    atol=1e-9,
    hint="Compute both branches; the elbow is at L1 (cos q1, sin q1). Compare its height with the line's at the same x.",
    mistakes=lambda: {
        'that is always the "down" branch; left of the base it puts the elbow above the line': lambda x, y, p: ik(x, y, p, "down")
    },
    cases=_target,
    forbidden=lambda: (kinematics.ik, kinematics.ik_trajectory, kinematics.project_to_workspace),
)
register(
    "3.7",
    "the Jacobian of a point on link 2",
    "jac_point(q, s, p) -> J, a 2 x 2 array (m/rad): d(x, y)/d(q1, q2) of the point s metres along link 2 from the elbow",
    lambda: _jac_point,
    atol=1e-9,
    hint="Write the point's position first (link 1, then s along link 2), then differentiate it by each joint angle.",
    mistakes=lambda: {"joint 1 turns link 2 too: its column needs s, not L2": _s_in_second_column_only},
    cases=_point_case,
    forbidden=lambda: (kinematics.jacobian,),  # and its compiled copy (twolink._core.KERNELS)
)
