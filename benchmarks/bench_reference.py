"""Speed of the task-space -> joint reference conversion (Chapter 3).

Baseline, measured in the same run: the straightforward way, one Python-level :func:`~twolink.kinematics.ik`
call and one ``np.linalg.solve`` per 1 ms sample of a 5 s trajectory (5001 samples). Each line compares
one vectorised operation with that loop:

* ``reference_A_evaluate``: :meth:`~twolink.reference.JointReference.evaluate` of trajectory A at the 5001 samples;
* ``reference_B_build_hold``: building the ``"hold"`` reference of trajectory B (validity on a 20 000-interval
  grid plus bisection of the workspace crossings);
* ``reference_B_evaluate_project``: the ``"project"`` reference of B at the 5001 samples (nearest workspace point
  where the target is out of reach);
* ``workspace_boundary``: the exact workspace boundary (721 polar angles).

Run ``python benchmarks/bench_reference.py [--quick]`` or all benchmarks with ``python benchmarks/run.py``.
"""

from __future__ import annotations

import sys

import numpy as np
from run import best_time, report

from twolink.kinematics import ik, jacobian, workspace_boundary
from twolink.reference import JointReference
from twolink.trajectory import TRAJECTORY_A, TRAJECTORY_B

T = np.arange(5001) * 1e-3


def loop_reference(traj, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The baseline: IK and the inverse Jacobian one sample at a time."""
    pos, vel, _ = traj.evaluate(t)
    q = np.empty((t.size, 2))
    qd = np.empty((t.size, 2))
    for k in range(t.size):
        q[k] = ik(pos[k, 0], pos[k, 1])
        qd[k] = np.linalg.solve(jacobian(q[k]), vel[k])
    return q, qd


def main(quick: bool = False) -> dict:
    rep = 2 if quick else 10
    base = best_time(lambda: loop_reference(TRAJECTORY_A, T), 1 if quick else 3)
    refA = JointReference(TRAJECTORY_A)
    q_loop, qd_loop = loop_reference(TRAJECTORY_A, T)
    q_vec, qd_vec, _ = refA.evaluate(T)
    assert np.allclose(q_loop, q_vec, atol=1e-12) and np.allclose(qd_loop, qd_vec, atol=1e-9), "vectorised != loop"
    refB = JointReference(TRAJECTORY_B, policy="project")
    out = {
        "reference_A_evaluate": report("reference_A_evaluate (5001 samples)", best_time(lambda: refA.evaluate(T), rep), base),
        "reference_B_build_hold": report(
            "reference_B_build_hold", best_time(lambda: JointReference(TRAJECTORY_B, policy="hold"), rep), base
        ),
        "reference_B_evaluate_project": report(
            "reference_B_evaluate_project (5001 samples)", best_time(lambda: refB.evaluate(T), rep), base
        ),
        "workspace_boundary": report("workspace_boundary (721 angles)", best_time(workspace_boundary, rep), base),
    }
    return out


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
