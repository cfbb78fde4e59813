"""Speed of the Chapter 2 joint PID: one 5 s run, a 1000-gain Ku sweep, and the stability model over 10^4 poses.

Each timing is compared with a baseline measured in the same run:

* ``pid_5s``: :func:`twolink.sim.simulate` against the MATLAB way, ``scipy.integrate.solve_ivp``
  called once per 1 ms step with the PID evaluated in Python (target: >= 500x faster);
* ``ku_sweep_1000``: :func:`twolink.batch.ku_sweep` over 1000 gains (target: < 2 s on 2 cores) against
  1000 separate :func:`twolink.batch.step_experiment` calls (a Python loop over the compiled simulator).
* ``loop_spectral_radius_1e4``: :func:`twolink.stability.loop_spectral_radius` over 10^4 poses at once (target:
  < 1 s) against one call per pose.

Run ``python benchmarks/bench_pid.py [--quick]`` or all benchmarks with ``python benchmarks/run.py [--quick]``;
``--quick`` times the solve_ivp baseline on 0.5 s of simulated time and the loop baseline on 50 calls, and scales them.
"""

from __future__ import annotations

import sys

import numpy as np
from run import best_time, report
from scipy.integrate import solve_ivp

from twolink.batch import ku_sweep, step_experiment
from twolink.dynamics import forward_dynamics, gravity
from twolink.gains import REPORT_GAINS_WITH_G, JointPID
from twolink.sim import simulate
from twolink.stability import loop_spectral_radius
from twolink.trajectory import JOINT_TRAJECTORY

Q0 = np.radians([30.0, 75.0])


def compiled_pid_5s():
    """The compiled 5 s joint-PID run on the report's joint trajectory: this file's subject, and the machine's yardstick."""
    return simulate(Q0, 5.0, controller=JointPID(REPORT_GAINS_WITH_G), reference=JOINT_TRAJECTORY)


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


def main(quick: bool = False) -> dict:
    """Time both benchmarks; ``quick`` times the baselines on shorter runs and scales them (a smoke run)."""
    run = compiled_pid_5s
    fast = best_time(run, 3 if quick else 20)  # best_time warms up the compiled kernel first
    t_base = 0.5 if quick else 5.0
    kept = {}  # the baseline's last result, to compare the two runs without a third baseline call
    base = best_time(lambda: kept.update(q=baseline_solve_ivp(t_base)), 1) * 5.0 / t_base
    q_base = kept["q"]
    err = float(np.degrees(np.abs(q_base - run().q[: q_base.shape[0]]).max()))
    out = {"pid_5s": report("pid_5s (baseline: solve_ivp per 1 ms step)", fast, base, target=500)}
    out["pid_5s"]["max_difference_deg"] = err
    print(f"  the two 5 s runs agree to {err:.1e} deg")

    kp = np.linspace(1.0, 700.0, 1000)
    sweep = best_time(lambda: ku_sweep(kp, 1), 1 if quick else 3)
    s = ku_sweep(kp, 1)
    n_loop = 50 if quick else kp.size
    loop = best_time(lambda: [step_experiment(float(k), 1, t_end=0.2, size_deg=0.01) for k in kp[:n_loop]], 1)
    loop *= kp.size / n_loop
    out["ku_sweep_1000"] = report("ku_sweep_1000 (baseline: 1000 step_experiment calls)", sweep, loop)
    out["ku_sweep_1000"].update(Ku=s.Ku, Tu=s.Tu)
    print(f"  Ku1 = {s.Ku:.1f}, Tu1 = {s.Tu * 1e3:.1f} ms; sweep target < 2 s: {'met' if sweep < 2.0 else 'NOT met'}")

    # the stability model over 10^4 poses (vectorised) against one call per pose
    poses = np.random.default_rng(0).uniform(-1.5, 1.5, size=(10_000, 2))
    vec = best_time(lambda: loop_spectral_radius(poses, REPORT_GAINS_WITH_G), 1 if quick else 3)
    n_one = 100 if quick else 1000
    one = best_time(lambda: [loop_spectral_radius(q, REPORT_GAINS_WITH_G) for q in poses[:n_one]], 1) * poses.shape[0] / n_one
    out["loop_spectral_radius_1e4"] = report("loop_spectral_radius over 1e4 poses (baseline: one call per pose)", vec, one)
    print(f"  target < 1 s: {'met' if vec < 1.0 else 'NOT met'}")
    return out


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
