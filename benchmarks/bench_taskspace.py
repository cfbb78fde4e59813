"""Speed of the task-space outer loop (Chapter 4).

Baseline for one run: the same loop written with the public, validating building blocks
(:class:`~twolink.taskspace.TaskSpacePI`, :func:`~twolink.kinematics.fk`,
:func:`~twolink.kinematics.jacobian`, :func:`~twolink.taskspace.joint_velocity`,
:meth:`~twolink.sim.JointLoop.step`) measured in the same run. Baseline for the sweep: the
single-run function called for every grid point.
"""

from __future__ import annotations

import time

import numpy as np

from twolink.control import REPORT_GAINS_WITH_G, JointPID
from twolink.kinematics import fk, jacobian
from twolink.sim import JointLoop
from twolink.taskspace import (
    REPORT_TASK_GAINS_WITH_G,
    TaskSpacePI,
    joint_velocity,
    run_task_space,
    start_configuration,
    sweep_gains,
)
from twolink.trajectory import TRAJECTORY_A

CTRL = JointPID(REPORT_GAINS_WITH_G)


def _naive_run():
    loop = JointLoop(CTRL, start_configuration(TRAJECTORY_A), t_end=5.0, joint_limits=True)
    pi = TaskSpacePI(REPORT_TASK_GAINS_WITH_G, period=0.01)
    for n in range(loop.n_periods):
        pos, vel = TRAJECTORY_A(np.array([n * 0.01]))
        q = loop.q
        v = pi.command(np.array(fk(q)), pos[0], vel[0])
        loop.step(joint_velocity(jacobian(q), v))
    return loop.result()


def _best(f, repeat: int) -> float:
    f()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> dict:
    base = _best(_naive_run, 3)
    one = _best(lambda: run_task_space(TRAJECTORY_A, CTRL, REPORT_TASK_GAINS_WITH_G), 10)
    print(
        f"task-space run, 5 s: {one * 1e3:.2f} ms (baseline {base * 1e3:.1f} ms, public building blocks; ratio {base / one:.1f}x)"
    )
    kp, ki = np.linspace(0, 50, 21), np.linspace(0, 2, 21)
    grid = kp.size * ki.size
    sweep1 = _best(lambda: sweep_gains(TRAJECTORY_A, CTRL, kp, ki, workers=1), 1)
    sweep2 = _best(lambda: sweep_gains(TRAJECTORY_A, CTRL, kp, ki, workers=2), 2)
    loop_est = one * grid
    print(
        f"gain sweep {grid} runs, 1 thread: {sweep1 * 1e3:.0f} ms "
        f"(baseline {loop_est:.2f} s, run_task_space per point; ratio {loop_est / sweep1:.1f}x)"
    )
    print(
        f"gain sweep {grid} runs, 2 threads: {sweep2 * 1e3:.0f} ms "
        f"(baseline {sweep1 * 1e3:.0f} ms, 1 thread; ratio {sweep1 / sweep2:.2f}x)"
    )
    return {"run_ms": one * 1e3, "run_baseline_ms": base * 1e3, "sweep1_s": sweep1, "sweep2_s": sweep2, "grid": grid}


if __name__ == "__main__":
    main()
