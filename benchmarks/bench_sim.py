"""Chapter 1: a 5 s simulation against the MATLAB-style baseline (scipy solve_ivp once per 1 ms step)."""

from __future__ import annotations

import numpy as np
from run import best_time, report
from scipy.integrate import solve_ivp

from twolink import RobotParams
from twolink.dynamics import gravity
from twolink.gains import gravity_compensation
from twolink.sim import simulate


def lean_rhs(p: RobotParams):
    """A plain-numpy right-hand side (no input checks), as a careful MATLAB-to-Python port would write it."""
    L1, m2, rc2, I2, fr = p.L1, p.m2, p.rc2, p.I2, p.friction
    k11 = p.m1 * p.rc1**2 + p.I1 + m2 * (L1**2 + rc2**2) + I2
    a22 = m2 * rc2**2 + I2
    g1c, g2c = p.g * (p.m1 * p.rc1 + m2 * L1), p.g * m2 * rc2

    def rhs(t, s, tau):
        q1, q2, w1, w2 = s
        c2, s2 = np.cos(q2), np.sin(q2)
        a11, a12 = k11 + 2 * m2 * L1 * rc2 * c2, a22 + m2 * L1 * rc2 * c2
        h, c12 = m2 * L1 * rc2 * s2, np.cos(q1 + q2)
        A = np.array([[a11, a12], [a12, a22]])
        b = np.array(
            [
                tau[0] + h * (2 * w1 * w2 + w2 * w2) - g1c * np.cos(q1) - g2c * c12 - fr * w1,
                tau[1] - h * w1 * w1 - g2c * c12 - fr * w2,
            ]
        )
        return np.r_[w1, w2, np.linalg.solve(A, b)]

    return rhs


def matlab_style(t_end: float = 5.0, p: RobotParams | None = None) -> np.ndarray:
    """The original code's loop: tau = G(q) refreshed every 10 ms, ode45 (here RK45, default tolerances) per 1 ms step."""
    p = p or RobotParams()
    rhs = lean_rhs(p)
    x = np.array([0.3, -0.2, 0.0, 0.0])
    tau = np.zeros(2)
    for k in range(round(t_end / 1e-3)):
        if k % 10 == 0:  # integer counter: the 10 ms hold
            tau = gravity(x[:2], p)
        x = solve_ivp(rhs, (0, 1e-3), x, args=(tau,)).y[:, -1]
    return x


class PythonGravity:
    """tau = G(q) written as a Python JointController (the loop for student controllers)."""

    def torque(self, t, q, qd, q_ref, qd_ref):
        return gravity(q)


def main(quick: bool = False) -> dict:
    base = best_time(lambda: matlab_style(1.0 if quick else 5.0), 1) * (5.0 if quick else 1.0)
    fast = best_time(lambda: simulate((0.3, -0.2), 5.0, controller=gravity_compensation()), 3 if quick else 20)
    out = {"ch1_5s_sim": report("Chapter 1, 5 s simulation with tau = G(q)", fast, base, target=500)}
    py = best_time(lambda: simulate((0.3, -0.2), 5.0, controller=PythonGravity()), 1 if quick else 5)
    out["python_controller"] = report("5 s simulation, tau = G(q) as a Python JointController", py, base, target=10)
    return out


if __name__ == "__main__":
    main()
