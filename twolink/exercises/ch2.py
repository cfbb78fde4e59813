"""Exercises of Chapter 2 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

import functools

import numpy as np

from .. import batch, control, sim, stability
from ..dynamics import mass_matrix
from ..errors import SimulationDiverged
from ..gains import JointPID, PIDGains
from ..params import RobotParams
from ..trajectory import JOINT_TRAJECTORY
from ._base import describe_value, register

#: The specification of Exercise 2.6: the 1 deg step of each joint (other joint free, from q = (0, 0),
#: 10 ms hold, 1 ms PID, gravity fed forward) settles to 5 % within this time (s), with at most this overshoot (%),
#: and rho < 1 at every pose of a grid over the joint limits.
DESIGN_SPEC = {"settling_5": 0.025, "overshoot": 5.0}


def _inertia(joint: int, other: str, p: RobotParams, q2: float = np.pi / 2) -> float:
    """Joint ``joint``'s effective inertia at q = (0, q2), the other joint ``other`` ("locked" or "free")."""
    return float(control.effective_inertia((0.0, q2), joint, other, p))


def _ku1(p: RobotParams, q2: float, other: str = "free") -> float:
    """The predicted ultimate gain of joint 1 of the arm p at q = (0, q2), 10 ms hold."""
    return float(control.predicted_ultimate(_inertia(1, other, p, q2), 0.01, friction=p.friction)[0])


def _ch2_deadbeat(p: RobotParams):
    T = 0.01
    J = _inertia(2, "free", p)
    if p.friction == 0.0:
        return J / T
    a = float(np.exp(-p.friction * T / J))  # z = a - (Kp/b)(1 - a) = 0
    return p.friction * a / (1.0 - a)


def _pid_cases(rng):
    g = PIDGains(Kp=rng.uniform(1, 300, 2), Ki=rng.uniform(0, 50, 2), Kd=rng.uniform(0, 0.2, 2))
    e, e_prev, E = rng.normal(size=(3, 2))
    return e, e_prev, E, g, float(rng.choice([1e-3, 2e-3]))


def _current_error_in_integral(e, e_prev, integral, gains, dt):  # a plausible slip: E += e dt
    e, e_prev = np.asarray(e, dtype=float), np.asarray(e_prev, dtype=float)
    E = np.asarray(integral, dtype=float) + e * dt
    K = gains.as_array()
    return K[0] * e + K[1] * E + K[2] * (e - e_prev) / dt, E


def _map_cases(rng):
    hold = float(rng.choice([5e-3, 1e-2, 2e-2]))
    return float(rng.uniform(10, 400)), float(rng.uniform(0, 0.3)), float(rng.uniform(0.2, 3.0)), 1e-3, hold


def _map_one_step_late(Kp, Kd, J, dt, hold):
    return stability.joint_period_map(Kp, Kd, J, dt, hold + dt)


def _kd_edge() -> float:
    from scipy.optimize import brentq

    rho = lambda kd: float(np.abs(np.linalg.eigvals(stability.joint_period_map(150.0, kd, 1.5, 1e-3, 1e-2))).max())  # noqa: E731
    return float(brentq(lambda kd: rho(kd) - 1.0, 0.0, 10.0, xtol=1e-12))


def _judge_design(gains, p: RobotParams):
    """Exercise 2.6: do the reader's joint gains meet :data:`DESIGN_SPEC` on the arm p?"""
    if not isinstance(gains, PIDGains):
        return "blank", f"expected a twolink.gains.PIDGains, got {describe_value(gains)}"
    if np.allclose(gains.as_array(), control.design_gains(p).as_array()):
        return "wrong", "these are design_gains' gains; the exercise asks for gains you choose by hand"
    q = np.stack(np.meshgrid(np.linspace(*p.q1_limits, 7), np.linspace(*p.q2_limits, 13), indexing="ij"), -1).reshape(-1, 2)
    rho = stability.loop_spectral_radius(q, gains, p)
    k = int(np.argmax(rho))
    if rho[k] >= 1.0:
        where = np.degrees(q[k]).round(0).tolist()
        return "wrong", f"the loop is unstable: rho = {rho[k]:.3f} at q = {where} deg (the coupled joints, not one joint alone)"
    problems = []
    for j in (1, 2):
        _, m = batch.step_experiment(gains.Kp[j - 1], joint=j, Ki=gains.Ki[j - 1], Kd=gains.Kd[j - 1], params=p)
        if m is None:
            problems.append(f"joint {j}'s step diverges")
            continue
        if m.overshoot > DESIGN_SPEC["overshoot"]:
            problems.append(f"joint {j}'s step overshoots by {m.overshoot:.1f} % (at most {DESIGN_SPEC['overshoot']:g} %)")
        if not m.settling_5 <= DESIGN_SPEC["settling_5"]:
            t = "never" if not np.isfinite(m.settling_5) else f"in {m.settling_5 * 1e3:.0f} ms"
            problems.append(f"joint {j}'s step settles to 5 % {t} (within {DESIGN_SPEC['settling_5'] * 1e3:.0f} ms)")
    return ("wrong", "; ".join(problems)) if problems else None


def _ch2_model_free_error(p: RobotParams, omega: float) -> float:
    A = mass_matrix(JOINT_TRAJECTORY(np.array([2.5]))[0][0], p)
    controller = JointPID(control.pd_position_gains((A[0, 0], A[1, 1]), omega=omega), gravity_compensation=False)
    q0 = JOINT_TRAJECTORY(np.array([0.0]))[0][0]
    try:
        res = sim.simulate(q0, 5.0, controller=controller, reference=JOINT_TRAJECTORY, params=p)
    except SimulationDiverged:
        return float("inf")
    return float(batch.joint_tracking_metrics(res)["max_error_deg"].max())


@functools.lru_cache(maxsize=4)  # keyed by the arm (a frozen RobotParams)
def _ch2_smallest_omega(p: RobotParams) -> float:
    grid = np.arange(5.0, 60.01, 1.0)
    ok = [_ch2_model_free_error(p, w) < 1.0 for w in grid]
    if not any(ok):
        return float("nan")
    i = ok.index(True)
    if i == 0:
        return float(grid[0])
    lo, hi = float(grid[i - 1]), float(grid[i])
    for _ in range(30):  # bisection on "max error < 1 deg"
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _ch2_model_free_error(p, mid) < 1.0 else (mid, hi)
    return hi


def _ch2_pose_band(p: RobotParams):
    from scipy.optimize import brentq

    f = lambda deg: _ku1(p, np.radians(deg)) - 0.95 * _ku1(p, np.radians(90.0))  # noqa: E731
    return 0.0 if f(0.0) >= 0 else float(brentq(f, 0.0, 90.0, xtol=1e-10))


register(
    "2.1",
    "deadbeat gain Kp2 (joint 1 free, q2 = 90 deg, 10 ms hold)",
    "one number in N m s/rad",
    _ch2_deadbeat,
    rtol=0.01,
    hint="Deadbeat: the sampled pole of eq. (eq-sampled-pole) is zero. Which inertia does joint 2 see when joint 1 is free?",
    mistakes=lambda p: {
        "that is the gain with joint 1 locked (J = a22); here joint 1 is free": _inertia(2, "locked", p) / 0.01,
        "that is K_u = 2J/T, where z = -1 and the loop oscillates; deadbeat is z = 0": 2 * _inertia(2, "free", p) / 0.01,
    },
)
register(
    "2.2",
    "Ku1 with joint 2 locked at q2 = 90 deg, 10 ms hold",
    "one number in N m s/rad",
    lambda p: _ku1(p, np.pi / 2, "locked"),
    rtol=0.02,
    hint="Which inertia does joint 1's torque accelerate when joint 2 cannot move relative to link 1?",
    mistakes=lambda p: {
        "that is the value with joint 2 free (the Schur complement); here joint 2 is locked": 2.0 * _inertia(1, "free", p) / 0.01
    },
)
register(
    "2.3",
    "smallest omega_n (zeta = 1) with a model-free max joint error below 1 deg",
    "one number in rad/s (to within 0.25)",
    _ch2_smallest_omega,
    atol=0.25,
    hint="The sag shrinks as the integral gain grows: find where the model-free run's largest error crosses 1 deg.",
)
register(
    "2.4",
    "smallest elbow angle q2 in [0, 90] deg where Ku1 (joint 2 free) is within 5 % of its maximum",
    "one number in deg",
    _ch2_pose_band,
    atol=0.1,
    hint="Ku1 follows joint 1's free-joint inertia; solve for the angle where it is 95 % of its value at 90 deg.",
    mistakes=lambda p: {
        "that takes 5 % off cos^2 q2, not off Ku1 itself": float(np.degrees(np.arccos(np.sqrt(0.95)))),
        "that is in rad; the exercise asks for degrees": float(np.radians(_ch2_pose_band(p))),
    },
)
register(
    "2.5",
    "one step of the discrete PID",
    "pid_step(e, e_prev, integral, gains, dt) -> (u, integral), each an array of 2 (N m and rad)",
    "stability.pid_step",
    atol=1e-9,
    rtol=1e-9,
    hint="Follow eq. (eq-discrete) term by term: which error goes into the integral, and when?",
    mistakes=lambda: {
        "the integral takes this step's error; eq. (eq-discrete) adds the previous one": _current_error_in_integral
    },
    cases=_pid_cases,
    forbidden=lambda: (stability.pid_step,),  # and the compiled loops that hold a copy of it (twolink._core.KERNELS)
)
register(
    "2.6",
    "joint gains by hand to a specification",
    "a PIDGains(Kp=(Kp1, Kp2), Ki=(Ki1, Ki2), Kd=(Kd1, Kd2)) in N m s/rad, N m/rad, N m s^2/rad",
    judge=_judge_design,
    hint="One joint alone has the sampled pole of eq. (eq-sampled-pole): where does the error fall fastest without "
    "alternating? Then test the coupled loop with rho (Section 4) and keep a margin.",
)
register(
    "2.7",
    "the one-period map of one joint under P and D with the torque held",
    "joint_map(Kp, Kd, J, dt, hold) -> Phi, a 2 x 2 array on (w, e_prev)",
    "stability.joint_period_map",
    atol=1e-9,
    rtol=1e-9,
    hint="Work out the torque the first controller step computes and holds; the speed at the end follows, and so "
    "does the error the last controller step of the period saw.",
    mistakes=lambda: {
        "e_prev at the end of the period looks one controller step late: it is the error of the last step, at T - dt": (
            _map_one_step_late
        )
    },
    cases=_map_cases,
    forbidden=lambda: (stability.joint_period_map, stability.loop_eigenvalues, stability.loop_spectral_radius),
)
register(
    "2.8",
    "smallest Kd that makes rho > 1 for Kp = 150, J = 1.5 kg m^2, dt = 1 ms, hold = 10 ms",
    "one number in N m s^2/rad",
    lambda p: _kd_edge(),  # no arm: the exercise gives J
    rtol=1e-3,
    hint="rho of your map grows with Kd: find where it crosses 1 (a root finder on rho - 1).",
)
