"""Speed of the task-space outer loop (Chapter 4).

Baseline for one run: the same loop written with the public, validating building blocks
(:class:`~twolink.taskspace.TaskSpacePI`, :func:`~twolink.kinematics.fk`,
:func:`~twolink.kinematics.jacobian`, :func:`~twolink.conversion.joint_velocity`,
:meth:`~twolink.sim.JointLoop.step`) measured in the same run. Baseline for the sweep: the
single-run function called for every grid point.
"""

from __future__ import annotations

import numpy as np
from run import best_time, report

from twolink.conversion import joint_velocity
from twolink.gains import REPORT_GAINS_WITH_G, REPORT_TASK_GAINS_WITH_G, JointPID
from twolink.kinematics import fk, jacobian
from twolink.sim import JointLoop
from twolink.taskspace import TaskSpacePI, run_task_space, start_configuration, sweep_gains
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


def main(quick: bool = False) -> dict:
    base = best_time(_naive_run, 1 if quick else 3)
    one = best_time(lambda: run_task_space(TRAJECTORY_A, CTRL, REPORT_TASK_GAINS_WITH_G), 3 if quick else 10)
    out = {"run": report("Chapter 4, 5 s task-space run (baseline: the loop from public building blocks)", one, base)}
    n = 7 if quick else 21
    kp, ki = np.linspace(0, 50, n), np.linspace(0, 2, n)
    sweep1 = best_time(lambda: sweep_gains(TRAJECTORY_A, CTRL, kp, ki, workers=1), 1)
    sweep2 = best_time(lambda: sweep_gains(TRAJECTORY_A, CTRL, kp, ki, workers=2), 1 if quick else 2)
    out["sweep1"] = report(
        f"Chapter 4, gain sweep of {n * n} runs, 1 thread (baseline: run_task_space per point)", sweep1, one * n * n
    )
    out["sweep2"] = report(f"Chapter 4, gain sweep of {n * n} runs, 2 threads (baseline: 1 thread)", sweep2, sweep1)
    return out


if __name__ == "__main__":
    main()
