"""Speed of Chapter 5 (:mod:`twolink.avoidance`): one obstacle run, and the evaluation of both strategies over N obstacles.

Baselines, measured in the same run:

* one run: the same 6 s task-space loop written with the public per-call API
  (:class:`~twolink.taskspace.TaskSpacePI`, :func:`~twolink.kinematics.jacobian`,
  :func:`~twolink.conversion.joint_velocity`, :meth:`~twolink.sim.JointLoop.step`), without any
  sensing, i.e. what Chapter 4's loop costs written plainly; a ratio near 1 means sensing,
  mapping, fitting and the checks cost about as much as the public API's per-call checks save;
* the evaluation: the same runs on one worker (the ratio is the parallel speed-up).

Run ``python benchmarks/bench_avoidance.py [--quick]`` (N = 500; quick: N = 20) or all
benchmarks with ``python benchmarks/run.py``.
"""

from __future__ import annotations

import sys

import numpy as np
from run import best_time, report

from twolink.avoidance import Circle, evaluate, random_obstacle, run_avoidance
from twolink.control import design_gains
from twolink.conversion import joint_velocity
from twolink.gains import REPORT_TASK_GAINS_WITH_G, JointPID
from twolink.kinematics import fk, jacobian
from twolink.sim import JointLoop
from twolink.taskspace import TaskSpacePI, start_configuration
from twolink.trajectory import TRAJECTORY_A


def plain_task_loop(t_end: float = 6.0) -> None:
    """The baseline: trajectory A under eq. 29 with the public per-call API, no sensing."""
    q0 = start_configuration(TRAJECTORY_A)
    loop = JointLoop(JointPID(design_gains(), gravity_compensation=True), q0, t_end=t_end, joint_limits=True)
    pi = TaskSpacePI(REPORT_TASK_GAINS_WITH_G, period=loop.hold)
    t = np.arange(loop.n_periods) * loop.hold
    pos, vel = TRAJECTORY_A(t)
    for k in range(loop.n_periods):
        q = loop.q
        x, y = fk(q)
        v = pi.command((float(x), float(y)), pos[k], vel[k])
        loop.step(joint_velocity(jacobian(q), v, damping=1e-2))


def main(quick: bool = False) -> dict:
    rep = 2 if quick else 5
    n = 20 if quick else 500
    run_avoidance(Circle(5.0, 5.0, 0.1))  # load the compiled kernels
    base = best_time(plain_task_loop, rep)
    circle, _ = random_obstacle(0)
    out = {}
    for strategy in ("replan", "reactive"):
        t = best_time(lambda: run_avoidance(circle, strategy=strategy, noise=0.001, seed=0), rep)  # noqa: B023
        out[f"run_avoidance_{strategy}"] = report(
            f"run_avoidance ({strategy}, avoidable obstacle) vs plain task-space loop", t, base
        )
    m = max(10, n // 10)
    one = best_time(lambda: evaluate(m, workers=1), 1) * n / m
    two = best_time(lambda: evaluate(n, workers=2), 1)
    out["evaluate_2_workers"] = report(
        f"evaluate N={n}, both strategies, 2 workers vs 1 worker (extrapolated from N={m})", two, one
    )
    return out


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
