"""Exercises of Chapter 4 (registered on import of :mod:`twolink.exercises`).

In the order of the chapter: 4.1 one eq. 29 command by hand, 4.2 eq. 29 with a speed limit and
anti-windup (code), 4.4 the damping threshold, 4.5 the best final error beyond the reach, 4.6 what
damped least squares leaves undone (code), 4.7 task gains to a specification. (There is no 4.3.)
"""

from __future__ import annotations

from functools import partial

import numpy as np

from .. import _core, conversion
from ..gains import REPORT_GAINS_MODEL_FREE, REPORT_TASK_GAINS_MODEL_FREE, JointPID, TaskPIGains
from ..kinematics import jacobian
from ..params import RobotParams
from ..taskspace import TaskSpacePI, run_task_space
from ..trajectory import TRAJECTORY_A
from ._base import arm, describe_value, register


def _ch4_task_velocity(late: bool = False):
    g = REPORT_TASK_GAINS_MODEL_FREE
    e = np.array([1.00, 0.50]) - np.array([0.99, 0.52])
    integral = np.array([0.002, -0.001]) + (0.0 if late else e * 0.01)
    return np.array([0.10, -0.20]) + np.asarray(g.Kp) * e + np.asarray(g.Ki) * integral


def _task_pi_sat(e, integral, v_ref, Kp, Ki, T, v_max, *, wind_up: bool = False):
    """eq. 29 with the command's length limited to v_max and the integral held while it is limited."""
    vx, vy, ix, iy = _core.task_pi(e[0], e[1], integral[0], integral[1], v_ref[0], v_ref[1], Kp[0], Kp[1], Ki[0], Ki[1], T)
    v, new = np.array([vx, vy]), np.array([ix, iy])
    speed = float(np.hypot(vx, vy))
    if speed <= v_max:
        return v, new
    return v * (v_max / speed), (new if wind_up else np.asarray(integral, dtype=float).copy())


_wound_up = partial(_task_pi_sat, wind_up=True)


def _task_pi_cases(rng):
    """e (m), the integral so far (m s), v_ref (m/s); K_P (1/s), K_I (1/s^2); T (s), v_max (m/s: about half the
    commands are limited)."""
    e, integral, v_ref = rng.uniform(-0.05, 0.05, 2), rng.uniform(-0.01, 0.01, 2), rng.uniform(-0.3, 0.3, 2)
    Kp, Ki = rng.uniform(0.5, 60.0, 2), rng.uniform(0.1, 5.0, 2)
    return e, integral, v_ref, Kp, Ki, float(rng.choice([0.01, 0.02])), float(rng.uniform(0.2, 2.0))


def _ch4_damping_threshold(p: RobotParams):
    from scipy.optimize import brentq

    def smin(deg):
        return conversion.singular_values(jacobian([0.0, np.radians(deg)], p))[1] - conversion.DampingRule().epsilon

    return float(brentq(smin, 1e-3, 90.0, xtol=1e-10))


def _dls_residual(J, v, epsilon, lambda_max, *, squared: bool = True):
    """What damped least squares leaves undone: v - J qd, with the damping rule (lambda instead of lambda^2 if not squared)."""
    J, v, rule = np.asarray(J, dtype=float), np.asarray(v, dtype=float), conversion.DampingRule(epsilon, lambda_max)
    if squared:
        return v - J @ conversion.joint_velocity(J, v, damping=rule)
    lam = rule(conversion.singular_values(J)[1])
    return v - J @ (J.T @ np.linalg.solve(J @ J.T + lam * np.eye(2), v))


def _dls_cases(rng):
    p = arm(rng)
    q2 = rng.choice([rng.uniform(-0.12, 0.12), rng.uniform(0.2, 2.5)])  # near and far from the singularity
    J = jacobian([rng.uniform(-1.0, 1.0), q2], p)
    return J, rng.uniform(-0.5, 0.5, 2), 0.05, float(rng.uniform(0.02, 0.1))


def _judge_task_gains(gains, p: RobotParams):
    """Exercise 4.6: task gains with K_P <= 100/s on both axes and at most 2/3 of the report's RMS error (model-free)."""
    if not isinstance(gains, TaskPIGains):
        return "blank", f"expected a twolink.gains.TaskPIGains, got {describe_value(gains)}"
    if max(gains.Kp) > 100.0:
        return "wrong", f"K_P = {tuple(float(k) for k in gains.Kp)} /s: the specification allows at most 100/s on each axis"
    inner = JointPID(REPORT_GAINS_MODEL_FREE, gravity_compensation=False)
    target = 2 / 3 * run_task_space(TRAJECTORY_A, inner, REPORT_TASK_GAINS_MODEL_FREE, params=p).metrics().rms_error
    r = run_task_space(TRAJECTORY_A, inner, gains, params=p)
    rms = r.metrics().rms_error if r.completed else float("inf")
    if not rms <= target:
        return "wrong", f"the RMS error is {rms * 1e3:.2f} mm; the specification asks for at most {target * 1e3:.2f} mm"
    return None


register(
    "4.1",
    "task velocity commanded by eq. 29",
    "(v_Cx, v_Cy) in m/s",
    lambda p: _ch4_task_velocity(),  # no arm: the exercise gives every number
    atol=1e-6,
    hint="Form the error, then bring the running sum up to date for this instant before you use it.",
    mistakes=lambda p: {"the integral term uses the sum before this instant's e T was added": _ch4_task_velocity(late=True)},
)
register(
    "4.2",
    "eq. 29 with a speed limit and anti-windup",
    "task_pi_sat(e, integral, v_ref, Kp, Ki, T, v_max) -> (v_C, integral_new), each an array of 2 (m/s, m s)",
    lambda: _task_pi_sat,
    atol=1e-12,
    rtol=1e-12,
    hint="Compute eq. 29 as usual; if the command is longer than v_max, shorten it (same direction) and keep the "
    "integral where it was.",
    mistakes=lambda: {
        "while the command is limited the integral still grows (that is the windup to avoid)": _wound_up,
        "the speed limit is missing": lambda *a: _task_pi_sat(*a[:6], np.inf),
    },
    cases=_task_pi_cases,
    forbidden=lambda: (TaskSpacePI.command, TaskSpacePI.step),  # and what they call: twolink._core.task_pi
)
register(
    "4.3",
    "elbow angle where sigma_min of J reaches epsilon = 0.05 m/rad",
    "one number in deg, between 0 and 90",
    _ch4_damping_threshold,
    atol=0.05,
    hint="sigma_min grows with the elbow angle from 0 at the straight arm: find where it crosses epsilon.",
    mistakes=lambda p: {"that sets |det J| = epsilon, forgetting sigma_max": float(np.degrees(np.arcsin(0.05 / (p.L1 * p.L2))))},
)
register(
    "4.4",
    "smallest possible final task error for a target at (1.75, 0.40) m",
    "one number in m",
    lambda p: float(np.hypot(1.75, 0.40) - (p.L1 + p.L2)),
    atol=1e-3,
    hint="Which reachable point is nearest to a target beyond the reach, and how far is it from the target?",
    mistakes=lambda p: {"that is the x distance only": 1.75 - (p.L1 + p.L2)},
)
register(
    "4.5",
    "what damped least squares leaves undone",
    "dls_residual(J, v, epsilon, lambda_max) -> v - J qd, an array of 2 (m/s)",
    lambda: _dls_residual,
    atol=1e-10,
    rtol=1e-9,
    hint="Choose lambda by the rule from sigma_min, convert with eq. (eq-dls), then see what J does with the result. "
    "Far from the singularity nothing is left over.",
    mistakes=lambda: {"lambda went on the diagonal, not lambda^2": partial(_dls_residual, squared=False)},
    cases=_dls_cases,
    forbidden=lambda: (conversion.joint_velocity, conversion.DampingRule.__call__),  # and their kernels
)
register(
    "4.6",
    "task gains with K_P <= 100/s and at most 2/3 of the report's RMS error, model-free inner loop",
    "a TaskPIGains(Kp=(Kpx, Kpy), Ki=(Kix, Kiy)) in 1/s and 1/s^2",
    judge=_judge_task_gains,
    hint="The gain map shows how the RMS error falls with K_P; the specification caps it.",
)
