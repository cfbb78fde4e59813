"""Speed of the task-space -> joint reference conversion (Chapter 3).

Baseline, measured in the same run: the straightforward way, one Python-level IK call and one
``np.linalg.solve`` per 1 ms sample of a 5 s trajectory. Run: ``python benchmarks/bench_reference.py``.
"""

from __future__ import annotations

import time

import numpy as np

from twolink.kinematics import ik, jacobian, workspace_boundary
from twolink.reference import JointReference
from twolink.trajectory import TRAJECTORY_A, TRAJECTORY_B


def _best(fn, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _loop_reference(traj, t):
    pos, vel, _ = traj.evaluate(t)
    q = np.empty((t.size, 2))
    qd = np.empty((t.size, 2))
    for k in range(t.size):
        q[k] = ik(pos[k, 0], pos[k, 1])
        qd[k] = np.linalg.solve(jacobian(q[k]), vel[k])
    return q, qd


def main() -> dict:
    t = np.arange(5001) * 1e-3
    base = _best(lambda: _loop_reference(TRAJECTORY_A, t), repeat=2)
    out = {"baseline_loop_A": base}
    refA = JointReference(TRAJECTORY_A)
    out["reference_A_evaluate"] = _best(lambda: refA.evaluate(t))
    out["reference_B_build_hold"] = _best(lambda: JointReference(TRAJECTORY_B, policy="hold"))
    refB = JointReference(TRAJECTORY_B, policy="project")
    out["reference_B_evaluate_project"] = _best(lambda: refB.evaluate(t))
    out["workspace_boundary"] = _best(lambda: workspace_boundary())
    for name, v in out.items():
        if name == "baseline_loop_A":
            print(f"{name}: {1e3 * v:.1f} ms")
        else:
            print(f"{name}: {1e3 * v:.2f} ms (baseline {1e3 * base:.0f} ms, ratio {base / v:.0f}x)")
    return out


if __name__ == "__main__":
    main()
