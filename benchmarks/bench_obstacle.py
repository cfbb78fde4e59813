"""Speed of Chapter 5: one obstacle run, and the N = 500 evaluation of both strategies.

Baselines, measured in the same run:

* one run: the same 5 s task-space loop written with the public per-call API
  (:class:`~twolink.taskspace.TaskSpacePI`, :func:`~twolink.kinematics.jacobian`,
  :func:`~twolink.taskspace.joint_velocity`, :meth:`~twolink.sim.JointLoop.step`), without any
  sensing, i.e. what Chapter 4's loop costs; the ratio says what sensing, mapping, fitting and
  the checks add (a ratio near 1 means they are cheap);
* the evaluation: the same runs on one worker (the ratio is the parallel speed-up).

Usage: ``python benchmarks/bench_obstacle.py [n]`` (default n = 500).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from twolink.control import REPORT_GAINS_WITH_G, JointPID
from twolink.kinematics import fk, ik, jacobian
from twolink.obstacle import Circle, evaluate, random_obstacle, run_avoidance
from twolink.sim import JointLoop
from twolink.taskspace import REPORT_TASK_GAINS_WITH_G, TaskSpacePI, joint_velocity
from twolink.trajectory import TRAJECTORY_A


def _plain_task_loop(t_end: float = 5.5) -> None:
    q0 = ik(0.71, 1.08)
    loop = JointLoop(JointPID(REPORT_GAINS_WITH_G, gravity_compensation=True), q0, t_end=t_end, joint_limits=True)
    pi = TaskSpacePI(REPORT_TASK_GAINS_WITH_G)
    t = np.arange(loop.n_periods) * loop.hold
    pos, vel = TRAJECTORY_A(t)
    for k in range(loop.n_periods):
        q = loop.q
        x, y = fk(q)
        v = pi.command((float(x), float(y)), pos[k], vel[k])
        loop.step(joint_velocity(jacobian(q), v, damping=1e-2))


def _best(f, repeat: int = 5) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main(n: int = 500) -> dict:
    run_avoidance(Circle(5.0, 5.0, 0.1))  # load the compiled kernel
    base = _best(_plain_task_loop)
    circle, _ = random_obstacle(0)
    out = {"plain_task_loop_s": base}
    for strategy in ("replan", "reactive"):
        t = _best(lambda: run_avoidance(circle, strategy=strategy, noise=0.001, seed=0))  # noqa: B023
        out[f"run_avoidance_{strategy}_s"] = t
        print(
            f"run_avoidance ({strategy}, avoidable obstacle): {1e3 * t:.1f} ms "
            f"(baseline plain task-space loop {1e3 * base:.1f} ms, ratio {base / t:.2f}x)"
        )
    m = max(10, n // 10)
    t0 = time.perf_counter()
    evaluate(m, workers=1)
    one = (time.perf_counter() - t0) * n / m
    t0 = time.perf_counter()
    evaluate(n, workers=2)
    two = time.perf_counter() - t0
    out.update({"evaluate_1_worker_s_extrapolated": one, "evaluate_2_workers_s": two})
    print(
        f"evaluate N={n}, both strategies, 2 workers: {two:.1f} s "
        f"(baseline 1 worker {one:.1f} s extrapolated from N={m}, ratio {one / two:.2f}x)"
    )
    return out


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 500)
