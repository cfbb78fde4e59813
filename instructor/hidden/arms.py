"""Arms other than the course's for the hidden tests: the package's one table (:mod:`twolink.exercises._arms`).

The formative checks, the hidden tests and ``tests/arms.py`` draw from the same :data:`RANGES`; widen them there.
The hidden tests call the student's functions at random poses of such arms, so an arm need not reach the course's
paths (unlike ``tests/arms.py``'s ``draw_arm``, no arm is drawn again). An arm that a student does the course's tasks
on must: :func:`tasks_possible` is the rule by which ``draw_arm`` and each student's arm
(``tools/grading/student_arm.py``) are drawn again. Kept apart from ``tests/`` so that the instructor's side imports
nothing of it.
"""

import numpy as np

from twolink import RobotParams
from twolink.exercises._arms import RANGES, random_arm
from twolink.kinematics import ik_trajectory, reachable
from twolink.trajectory import TRAJECTORY_A, TRAJECTORY_B

__all__ = ["RANGES", "damped_arm", "path_reachable", "random_arm", "tasks_possible"]

_SAMPLES = np.linspace(0.0, 5.0, 501)  # the chapters' 10 ms grid over A and B


def path_reachable(p: RobotParams, trajectory) -> np.ndarray:
    """Whether each of the 501 samples (every 10 ms) of a 5 s trajectory is reachable by the arm ``p``."""
    xy = trajectory.evaluate(_SAMPLES)[0]
    return reachable(xy[:, 0], xy[:, 1], p)


def tasks_possible(p: RobotParams) -> bool:
    """Whether the course's tasks can be done on the arm ``p``: it reaches both ends of trajectory A elbow-down (every
    chapter starts the arm at rest at A's start; Chapter 5 ends at A's goal) and at least one point of B (Chapter 3).

    Examples
    --------
    >>> tasks_possible(RobotParams()), tasks_possible(RobotParams(L1=0.5, L2=0.3, rc1=0.25, rc2=0.15))
    (True, False)
    """
    (x0, x1), (y0, y1) = np.transpose(TRAJECTORY_A.positions)
    ends_of_A = bool(ik_trajectory([x0, x1], [y0, y1], p, "down")[1].all())
    return ends_of_A and bool(path_reachable(p, TRAJECTORY_B).any())


def damped_arm(rng: np.random.Generator) -> tuple[RobotParams, float]:
    """A light arm (links 0.2-0.4 m, 0.1-0.5 kg, uniform rods) and a slow torque hold (20, 30 or 40 ms) on which a free
    joint is held by its own friction: the elbow's b T / a22 is 1-3 (b within the book's 0-0.3 N m s/rad), so its
    ultimate gain lies well above eq-ku's 2 J / T (``tests/test_batch.py`` checks it against the exact sampled map).

    Examples
    --------
    >>> p, hold = damped_arm(np.random.default_rng(0))
    >>> 0.0 < p.friction <= 0.3 and hold in (0.02, 0.03, 0.04)
    True
    """
    hold = float(rng.choice([0.02, 0.03, 0.04]))
    L1 = round(float(rng.uniform(0.2, 0.4)), 3)
    L2 = round(L1 * float(rng.uniform(0.5, 0.9)), 3)
    m1, m2 = round(float(rng.uniform(0.2, 0.5)), 2), round(float(rng.uniform(0.1, 0.3)), 2)
    I1, I2 = round(m1 * L1**2 / 12, 6), round(m2 * L2**2 / 12, 6)
    a22 = m2 * (L2 / 2) ** 2 + I2
    friction = round(min(0.3, float(rng.uniform(1.0, 3.0)) * a22 / hold), 4)
    return RobotParams(L1=L1, L2=L2, m1=m1, m2=m2, rc1=L1 / 2, rc2=L2 / 2, I1=I1, I2=I2, friction=friction), hold
