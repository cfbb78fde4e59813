"""Speed of the Chapter 2 joint PID: one 5 s run, and a 1000-gain Ku sweep.

Each timing is compared with a baseline measured in the same run:

* ``pid_5s``: :func:`twolink.sim.simulate` against the MATLAB way, ``scipy.integrate.solve_ivp``
  called once per 1 ms step with the PID evaluated in Python (target: >= 500x faster);
* ``ku_sweep_1000``: :func:`twolink.batch.ku_sweep` over 1000 gains (target: < 2 s on 2 cores) against
  1000 separate :func:`twolink.batch.step_experiment` calls (a Python loop over the compiled simulator).

Run ``python benchmarks/bench_pid.py`` (``--quick`` shortens the baseline to 1 s of simulated time and scales it).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from twolink.batch import ku_sweep, step_experiment
from twolink.control import REPORT_GAINS_WITH_G, JointPID
from twolink.dynamics import forward_dynamics, gravity
from twolink.sim import simulate
from twolink.trajectory import JOINT_TRAJECTORY

Q0 = np.radians([30.0, 75.0])


def baseline_solve_ivp(t_end: float = 5.0, dt: float = 1e-3, n_sub: int = 10) -> np.ndarray:
    """The original code's structure: PID in Python every 1 ms, torque held 10 ms, ``solve_ivp`` over each step."""
    G = REPORT_GAINS_WITH_G.as_array()
    x = np.array([Q0[0], Q0[1], 0.0, 0.0])
    n = round(t_end / dt)
    t = np.arange(n + 1) * dt
    _, qd_ref = JOINT_TRAJECTORY(t)
    integ, eprev, tau = np.zeros(2), None, np.zeros(2)
    out = np.empty((n + 1, 2))
    out[0] = x[:2]
    for k in range(n):
        r = qd_ref[(k // n_sub) * n_sub]
        e = r - x[2:]
        if eprev is not None:
            integ = integ + eprev * dt
        d = np.zeros(2) if eprev is None else (e - eprev) / dt
        eprev = e
        if k % n_sub == 0:
            tau = G[0] * e + G[1] * integ + G[2] * d + gravity(x[:2])
        sol = solve_ivp(
            lambda _t, y, u=tau: np.concatenate([y[2:], forward_dynamics(y[:2], y[2:], u)]),
            (t[k], t[k + 1]),
            x,
            rtol=1e-6,
            atol=1e-9,
        )
        x = sol.y[:, -1]
        out[k + 1] = x[:2]
    return out


def best_of(f, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main(quick: bool = False) -> dict:
    results = {}
    # warm up the compiled kernels (numba cache or first compilation)
    simulate(Q0, 0.1, controller=JointPID(REPORT_GAINS_WITH_G), reference=JOINT_TRAJECTORY)
    ku_sweep(np.linspace(300, 400, 4), 1)

    run = lambda: simulate(Q0, 5.0, controller=JointPID(REPORT_GAINS_WITH_G), reference=JOINT_TRAJECTORY)  # noqa: E731
    fast = best_of(run, 20)
    t_base = 1.0 if quick else 5.0
    t0 = time.perf_counter()
    q_base = baseline_solve_ivp(t_base)
    base = (time.perf_counter() - t0) * 5.0 / t_base
    err = np.degrees(np.abs(q_base - run().q[: q_base.shape[0]]).max())
    results["pid_5s"] = {"time": fast, "baseline": base, "ratio": base / fast, "max_difference_deg": float(err)}
    print(
        f"pid_5s: {fast * 1e3:.2f} ms (baseline solve_ivp per 1 ms step {base:.2f} s, ratio {base / fast:.0f}x; "
        f"runs agree to {err:.1e} deg)"
    )

    kp = np.linspace(1.0, 700.0, 1000)
    sweep = best_of(lambda: ku_sweep(kp, 1), 3)
    s = ku_sweep(kp, 1)
    t0 = time.perf_counter()
    for k in kp:
        step_experiment(float(k), 1, t_end=0.2, size_deg=0.01)
    loop = time.perf_counter() - t0
    results["ku_sweep_1000"] = {"time": sweep, "baseline": loop, "ratio": loop / sweep, "Ku": s.Ku, "Tu": s.Tu}
    print(
        f"ku_sweep_1000: {sweep * 1e3:.0f} ms (baseline 1000 step_experiment calls {loop:.2f} s, ratio {loop / sweep:.1f}x; "
        f"Ku1 = {s.Ku:.1f}, Tu1 = {s.Tu * 1e3:.1f} ms)"
    )
    return results


if __name__ == "__main__":
    r = main(quick="--quick" in sys.argv)
    ok = r["pid_5s"]["ratio"] >= 500 and r["ku_sweep_1000"]["time"] < 2.0
    print("targets (>= 500x, sweep < 2 s):", "met" if ok else "NOT met")
