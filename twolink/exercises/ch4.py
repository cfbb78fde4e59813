"""Exercises of Chapter 4 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

import numpy as np

from . import Exercise, register


def _ch4_task_velocity():
    from ..taskspace import REPORT_TASK_GAINS_MODEL_FREE, TaskSpacePI

    pi = TaskSpacePI(REPORT_TASK_GAINS_MODEL_FREE, period=0.01)
    pi.integral = np.array([0.002, -0.001])
    return pi.command(p=(0.99, 0.52), p_ref=(1.00, 0.50), v_ref=(0.10, -0.20))


def _ch4_damping_threshold():
    from scipy.optimize import brentq

    from ..kinematics import jacobian
    from ..taskspace import DEFAULT_DAMPING, singular_values

    def smin(deg):
        return singular_values(jacobian([0.0, np.radians(deg)]))[1] - DEFAULT_DAMPING.epsilon

    return float(brentq(smin, 1e-3, 90.0, xtol=1e-10))


def _ch4_reach_limit():
    from ..params import RobotParams

    p = RobotParams()
    return float(np.hypot(1.75, 0.40) - (p.L1 + p.L2))


def _ch4_design():
    from ..control import REPORT_GAINS_MODEL_FREE, JointPID
    from ..taskspace import REPORT_TASK_GAINS_MODEL_FREE, TaskPIGains, run_task_space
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
        "4.4",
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
        "4.3",
        "task gains with K_Px <= 100/s and at most 2/3 of the report's RMS error, model-free inner loop",
        _ch4_design,
        hint="Your gains do not meet the specification yet: the RMS error falls roughly like 1/K_P (see the map of Section 5).",
        wrong=lambda: False,
    )
)
