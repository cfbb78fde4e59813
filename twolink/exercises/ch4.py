"""Exercises of Chapter 4 (registered on import of :mod:`twolink.exercises`).

In the order of the chapter: 4.1 one eq. 29 command by hand, 4.2 one eq. 29 step as code,
4.3 the Jacobian as code, 4.4 the damping threshold, 4.5 the best final error beyond the reach,
4.6 damped least squares as code, 4.7 a better gain setting.
"""

from __future__ import annotations

import numpy as np

from ._base import Exercise, register


def _ch4_task_velocity():
    from ..gains import REPORT_TASK_GAINS_MODEL_FREE
    from ..taskspace import TaskSpacePI

    pi = TaskSpacePI(REPORT_TASK_GAINS_MODEL_FREE, period=0.01)
    pi.integral = np.array([0.002, -0.001])
    return pi.command(p=(0.99, 0.52), p_ref=(1.00, 0.50), v_ref=(0.10, -0.20))


def _task_pi_step(e, integral, v_ref, Kp, Ki, T):
    """The package's eq. 29 step (:func:`twolink._core.task_pi`) in the exercise's signature."""
    from .. import _core

    vx, vy, ix, iy = _core.task_pi(e[0], e[1], integral[0], integral[1], v_ref[0], v_ref[1], Kp[0], Kp[1], Ki[0], Ki[1], T)
    return np.array([vx, vy]), np.array([ix, iy])


def _task_pi_step_late(e, integral, v_ref, Kp, Ki, T):
    """Plausible slip: the integral term uses the sum *before* this instant's e T is added."""
    e, integral = np.asarray(e), np.asarray(integral)
    return np.asarray(v_ref) + np.asarray(Kp) * e + np.asarray(Ki) * integral, integral + e * T


def _task_pi_cases(rng):
    return (
        rng.uniform(-0.05, 0.05, 2),  # e (m)
        rng.uniform(-0.01, 0.01, 2),  # integral so far (m s)
        rng.uniform(-0.3, 0.3, 2),  # v_ref (m/s)
        rng.uniform(0.5, 60.0, 2),  # K_P (1/s)
        rng.uniform(0.1, 5.0, 2),  # K_I (1/s^2)
        float(rng.choice([0.01, 0.02])),  # T (s)
    )


def _ch4_damping_threshold():
    from scipy.optimize import brentq

    from ..conversion import DEFAULT_DAMPING, singular_values
    from ..kinematics import jacobian

    def smin(deg):
        return singular_values(jacobian([0.0, np.radians(deg)]))[1] - DEFAULT_DAMPING.epsilon

    return float(brentq(smin, 1e-3, 90.0, xtol=1e-10))


def _ch4_reach_limit():
    from ..params import RobotParams

    p = RobotParams()
    return float(np.hypot(1.75, 0.40) - (p.L1 + p.L2))


def _dls(J, v, epsilon, lambda_max):
    """The package's conversion (:func:`twolink._core.task_to_joint` with a :class:`~twolink.conversion.DampingRule`)."""
    from ..conversion import DampingRule, joint_velocity

    return joint_velocity(J, v, damping=DampingRule(epsilon=epsilon, lambda_max=lambda_max))


def _dls_lambda_not_squared(J, v, epsilon, lambda_max):
    """Plausible slip: lambda instead of lambda^2 on the diagonal."""
    from ..conversion import DampingRule, singular_values

    J = np.asarray(J)
    lam = DampingRule(epsilon=epsilon, lambda_max=lambda_max)(singular_values(J)[1])
    return J.T @ np.linalg.solve(J @ J.T + lam * np.eye(2), v)


def _dls_cases(rng):
    from ..kinematics import jacobian
    from ..params import RobotParams

    p = RobotParams()
    q2 = rng.choice([rng.uniform(-0.12, 0.12), rng.uniform(0.2, 2.5)])  # near and far from the singularity
    J = jacobian([rng.uniform(-1.0, 1.0), q2], p)
    return J, rng.uniform(-0.5, 0.5, 2), 0.05, float(rng.uniform(0.02, 0.1))


def _jacobian(q1, q2, L1, L2):
    """The package's Jacobian (:func:`twolink._core.fk_jac`) as a (2, 2) array."""
    from .. import _core

    return np.array(_core.fk_jac(L1, L2, q1, q2)[2:]).reshape(2, 2)


def _jacobian_wrong(q1, q2, L1, L2):
    """Plausible slip: the first column forgets link 2's share."""
    return np.array([[-L1 * np.sin(q1), -L2 * np.sin(q1 + q2)], [L1 * np.cos(q1), L2 * np.cos(q1 + q2)]])


def _jacobian_cases(rng):
    return (
        float(rng.uniform(-np.pi, np.pi)),
        float(rng.uniform(-np.pi, np.pi)),
        float(rng.uniform(0.3, 1.5)),
        float(rng.uniform(0.3, 1.5)),
    )


def _ch4_design():
    from ..gains import REPORT_GAINS_MODEL_FREE, REPORT_TASK_GAINS_MODEL_FREE, JointPID, TaskPIGains
    from ..taskspace import run_task_space
    from ..trajectory import TRAJECTORY_A

    inner = JointPID(REPORT_GAINS_MODEL_FREE, gravity_compensation=False)
    Kp, Ki = 100.0, 5.0
    rms = run_task_space(TRAJECTORY_A, inner, TaskPIGains(Kp=(Kp, 0.5 * Kp), Ki=(Ki, 0.5 * Ki))).metrics().rms_error
    report = run_task_space(TRAJECTORY_A, inner, REPORT_TASK_GAINS_MODEL_FREE).metrics().rms_error
    return bool(Kp <= 100.0 and rms <= 2 / 3 * report)


register(
    Exercise(
        "4.1",
        "task velocity commanded by eq. 29, in m/s",
        _ch4_task_velocity,
        atol=1e-6,
        rtol=0.0,
        hint="e = p_ref - p; add e T to the running sum *first*, then v_C = v_ref + K_P e + K_I (sum), per axis.",
        wrong=lambda: np.array([0.602, -0.7005]),  # the integral before adding this instant's e T
    )
)
register(
    Exercise(
        "4.2",
        "one step of the task-space PI (eq. 29)",
        lambda: _task_pi_step,
        atol=1e-12,
        rtol=1e-12,
        hint="Return (v_C, new integral): add e T to the integral first, then v_C = v_ref + K_P e + K_I integral, per axis.",
        wrong=lambda: _task_pi_step_late,
        cases=_task_pi_cases,
        signature="task_pi_step(e, integral, v_ref, Kp, Ki, T) -> (v_C, integral_new)",
    )
)
register(
    Exercise(
        "4.4",
        "elbow angle where sigma_min of J reaches epsilon = 0.05 m/rad, in deg",
        _ch4_damping_threshold,
        atol=0.05,
        rtol=0.0,
        hint="Solve sigma_min(J(0, q2)) = epsilon for q2 in (0, 90) deg, e.g. with scipy.optimize.brentq.",
        wrong=lambda: float(np.degrees(np.arcsin(0.05 / 0.6))),  # |det J| = epsilon, forgetting sigma_max
    )
)
register(
    Exercise(
        "4.5",
        "smallest possible final task error for a target at (1.75, 0.40) m, in m",
        _ch4_reach_limit,
        atol=1e-3,
        rtol=0.0,
        hint="The nearest reachable point lies on the circle r = L1 + L2 in the target's direction.",
        wrong=lambda: 1.75 - 1.6,  # the x distance only
    )
)
register(
    Exercise(
        "4.6",
        "damped least squares with the damping rule (eqs. dls and damping)",
        lambda: _dls,
        atol=1e-10,
        rtol=1e-9,
        hint="lambda from sigma_min of J by the rule (0 when sigma_min >= epsilon); then qd = J^T (J J^T + lambda^2 I)^-1 v.",
        wrong=lambda: _dls_lambda_not_squared,
        cases=_dls_cases,
        signature="dls(J, v, epsilon, lambda_max) -> qd",
    )
)
register(
    Exercise(
        "4.3",
        "the Jacobian of the end-effector position",
        lambda: _jacobian,
        atol=1e-12,
        rtol=1e-12,
        hint="J[i, j] = d p_i / d q_j for p = (L1 cos q1 + L2 cos(q1+q2), L1 sin q1 + L2 sin(q1+q2)); q1 moves both links.",
        wrong=lambda: _jacobian_wrong,
        cases=_jacobian_cases,
        signature="jacobian(q1, q2, L1, L2) -> J (2, 2)",
    )
)
register(
    Exercise(
        "4.7",
        "task gains with K_Px <= 100/s and at most 2/3 of the report's RMS error, model-free inner loop",
        _ch4_design,
        hint="Your gains do not meet the specification yet: the RMS error falls roughly like 1/K_P (see the map).",
        wrong=lambda: False,
    )
)
