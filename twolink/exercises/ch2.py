"""Exercises of Chapter 2 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

import functools

import numpy as np

from ._base import Exercise, register


def _ch2_ku1_locked_bent():
    from ..control import effective_inertia, predicted_ultimate
    from ..params import RobotParams

    p = RobotParams()
    J = effective_inertia((0.0, np.pi / 2), 1, "locked", p)
    return float(predicted_ultimate(J, 0.01, friction=p.friction)[0])


def _ch2_ku1_free_bent():
    from ..control import effective_inertia

    return 2.0 * float(effective_inertia((0.0, np.pi / 2), 1, "free")) / 0.01


def _pid_reference():
    from ..stability import pid_step

    return pid_step


def _map_reference():
    from ..stability import joint_period_map

    return joint_period_map


def _pid_cases(rng):
    from ..gains import PIDGains

    g = PIDGains(Kp=rng.uniform(1, 300, 2), Ki=rng.uniform(0, 50, 2), Kd=rng.uniform(0, 0.2, 2))
    e, e_prev, E = rng.normal(size=(3, 2))
    return e, e_prev, E, g, float(rng.choice([1e-3, 2e-3]))


def _pid_wrong():
    def current_error_in_integral(e, e_prev, integral, gains, dt):  # a plausible slip: E += e dt
        e, e_prev = np.asarray(e, dtype=float), np.asarray(e_prev, dtype=float)
        E = np.asarray(integral, dtype=float) + e * dt
        K = gains.as_array()
        return K[0] * e + K[1] * E + K[2] * (e - e_prev) / dt, E

    return current_error_in_integral


def _map_cases(rng):
    hold = float(rng.choice([5e-3, 1e-2, 2e-2]))
    return float(rng.uniform(10, 400)), float(rng.uniform(0, 0.3)), float(rng.uniform(0.2, 3.0)), 1e-3, hold


def _map_wrong():
    from ..stability import joint_period_map

    return lambda Kp, Kd, J, dt, hold: joint_period_map(Kp, Kd, J, dt, hold + dt)  # one controller step too many


def _ch2_deadbeat():
    from ..control import effective_inertia
    from ..params import RobotParams

    p, T = RobotParams(), 0.01
    J = float(effective_inertia((0.0, np.pi / 2), 2, "free", p))
    if p.friction == 0.0:
        return J / T
    a = float(np.exp(-p.friction * T / J))  # z = a - (Kp/b)(1 - a) = 0
    return p.friction * a / (1.0 - a)


def _ch2_deadbeat_locked():
    from ..control import effective_inertia

    return float(effective_inertia((0.0, np.pi / 2), 2, "locked")) / 0.01


def _ch2_model_free_error(omega: float) -> float:
    from ..batch import joint_tracking_metrics
    from ..control import pd_position_gains
    from ..dynamics import mass_matrix
    from ..errors import SimulationDiverged
    from ..gains import JointPID
    from ..sim import simulate
    from ..trajectory import JOINT_TRAJECTORY

    A = mass_matrix(JOINT_TRAJECTORY(np.array([2.5]))[0][0])
    gains = pd_position_gains((A[0, 0], A[1, 1]), omega=omega)
    try:
        res = simulate(
            JOINT_TRAJECTORY(np.array([0.0]))[0][0],
            5.0,
            controller=JointPID(gains, gravity_compensation=False),
            reference=JOINT_TRAJECTORY,
        )
    except SimulationDiverged:
        return float("inf")
    return float(joint_tracking_metrics(res)["max_error_deg"].max())


@functools.lru_cache(maxsize=1)
def _ch2_smallest_omega() -> float:
    grid = np.arange(5.0, 60.01, 1.0)
    ok = [_ch2_model_free_error(w) < 1.0 for w in grid]
    if not any(ok):
        return float("nan")
    i = ok.index(True)
    if i == 0:
        return float(grid[0])
    lo, hi = float(grid[i - 1]), float(grid[i])
    for _ in range(30):  # bisection on "max error < 1 deg"
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _ch2_model_free_error(mid) < 1.0 else (mid, hi)
    return hi


def _ch2_pose_band():
    from scipy.optimize import brentq

    from ..control import effective_inertia, predicted_ultimate
    from ..params import RobotParams

    p = RobotParams()

    def ku(deg):
        J = float(effective_inertia((0.0, np.radians(deg)), 1, "free", p))
        return predicted_ultimate(J, 0.01, friction=p.friction)[0]

    f = lambda deg: ku(deg) - 0.95 * ku(90.0)  # noqa: E731
    return 0.0 if f(0.0) >= 0 else float(brentq(f, 0.0, 90.0, xtol=1e-10))


register(
    Exercise(
        "2.1",
        "Ku1 with joint 2 locked at q2 = 90 deg, 10 ms hold, in N m s/rad",
        _ch2_ku1_locked_bent,
        rtol=0.02,
        hint="Use Ku = 2 J / T with J the inertia joint 1's torque sees when joint 2 cannot move: the entry a11 of A(q) at q2 = 90 deg.",
        wrong=_ch2_ku1_free_bent,  # the free-joint Schur complement instead of a11
    )
)
register(
    Exercise(
        "2.2",
        "deadbeat gain Kp2 (joint 1 free, q2 = 90 deg, 10 ms hold), in N m s/rad",
        _ch2_deadbeat,
        rtol=0.01,
        hint="Deadbeat means z = 1 - Kp T / J = 0; with joint 1 free J is the Schur complement a22 - a12^2 / a11.",
        wrong=_ch2_deadbeat_locked,  # a22 / T: joint 1 treated as locked
    )
)
register(
    Exercise(
        "2.3",
        "smallest omega_n (zeta = 1) with a model-free max joint error below 1 deg, in rad/s",
        _ch2_smallest_omega,
        atol=0.25,
        rtol=0.0,
        hint="The sag scales like G / Ki = G / (omega_n^2 J): raise omega_n until the model-free run stays within 1 deg.",
        wrong=lambda: 20.0,  # the sound tuning of Section 3: about 1.2 deg model-free
    )
)
register(
    Exercise(
        "2.4",
        "smallest elbow angle q2 in [0, 90] deg where Ku1 (joint 2 free) is within 5 % of its maximum",
        _ch2_pose_band,
        atol=0.1,
        rtol=0.0,
        hint="Ku1 = 2 J1(q2) / T with J1 = a11 - a12^2 / a22; it is largest at q2 = 90 deg. Solve Ku1(q2) = 0.95 Ku1(90 deg).",
        wrong=lambda: float(np.degrees(np.arccos(np.sqrt(0.95)))),  # 5 % of cos^2 q2 instead of 5 % of Ku
    )
)
register(
    Exercise(
        "2.5",
        "one step of the discrete PID: pid_step(e, e_prev, integral, gains, dt) -> (u, integral)",
        _pid_reference,
        atol=1e-9,
        rtol=1e-9,
        hint="Update the integral with the previous error (E = E_prev + e_prev dt), then u = Kp e + Ki E + Kd (e - e_prev) / dt.",
        wrong=_pid_wrong,
        cases=_pid_cases,
        signature="pid_step(e, e_prev, integral, gains, dt) -> (u, integral)",
    )
)
register(
    Exercise(
        "2.6",
        "the one-period map of one joint under P and D with the torque held",
        _map_reference,
        atol=1e-9,
        rtol=1e-9,
        hint="The first step's torque -(Kp + Kd/dt) w - (Kd/dt) e_prev is held for T; e_prev at the end is the error "
        "of the last controller step, at T - dt.",
        wrong=_map_wrong,
        cases=_map_cases,
        signature="joint_period_map(Kp, Kd, J, dt, hold) -> 2 x 2 array",
    )
)
