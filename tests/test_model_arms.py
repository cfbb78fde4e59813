"""The stability model against the simulator on 200 drawn arms, without executing a notebook.

The chapters compare the model with a simulation in three places, under whatever arm
``twolink/params.py`` holds; ``make test-arms`` executes them under 24 arms. This test makes the same
comparisons, calling the package directly, on 200 arms drawn from the same ranges
(``tests/arms.py``, seeds 1000 to 1199), in about a minute:

* **the nudge** (Chapter 3 at A's goal, Chapter 4 at ``q2`` = 10 deg): a 1e-6 rad/s nudge at rest
  under the report's with-G gains, and under Chapter 2's sound tuning at 20 rad/s (a loop that is
  stable), measured over the periods where the linear model holds
  (:func:`twolink.stability.linear_growth`), grows by no more than the spectral radius, by the radius
  where it is above 1, and dies out where it is below 1;
* **the growth after B's entry** (Chapter 3): where the report's gains are unstable along the
  window the linear model covers, the velocity error grows by the model's radius along it;
* **the outer loop's limit** (Chapter 4, eq. ``eq-outer-char``): with an inner loop that is P on
  the velocity error, the task loop holding a point is stable at ``K_P T`` = 1.8 and unstable at 2.2,
  as the characteristic equation says for any inner loop.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from tests.arms import draw_arm
from twolink import RobotParams
from twolink.control import pd_position_gains
from twolink.dynamics import mass_matrix
from twolink.errors import SimulationDiverged
from twolink.gains import REPORT_GAINS_WITH_G, JointPID, PIDGains, TaskPIGains
from twolink.kinematics import ik
from twolink.reference import JointReference
from twolink.sim import simulate
from twolink.stability import linear_growth, loop_spectral_radius
from twolink.taskspace import run_task_space
from twolink.trajectory import TRAJECTORY_A, TRAJECTORY_B, CubicTrajectory

SEEDS = range(1000, 1200)
WITH_G = JointPID(REPORT_GAINS_WITH_G, gravity_compensation=True)
TOL = 0.05  # relative: the measured growth against the model's radius
T = 0.01  # the robot period (s)


@pytest.fixture(scope="module")
def arms() -> list[RobotParams]:
    return [RobotParams(**draw_arm(seed)) for seed in SEEDS]


def _nudged(q, controller, p: RobotParams):
    """A 1e-6 rad/s nudge of both joints at rest at q for 1 s (up to the last period before a divergence)."""
    try:
        return simulate(q, 1.0, controller=controller, params=p, qd0=(1e-6, 1e-6))
    except SimulationDiverged as err:
        return simulate(q, max(T, np.floor(err.time / T - 1) * T), controller=controller, params=p, qd0=(1e-6, 1e-6))


def test_a_nudge_grows_by_the_spectral_radius_on_200_arms(arms):
    n_up = n_down = n_fast = 0
    for p in arms:
        for q in (ik(*TRAJECTORY_A.positions[1], p), np.radians([0.0, 10.0])):  # Chapter 3's pose and Chapter 4's
            # the report's gains, and Chapter 2's sound tuning at omega = 20 rad/s (a stable loop to test the other side)
            sound = JointPID(pd_position_gains(np.diag(mass_matrix(q, p)), omega=20.0), gravity_compensation=True)
            for controller in (WITH_G, sound):
                rho = float(loop_spectral_radius(q, controller, p))
                lin = linear_growth(_nudged(q, controller, p), grow_by=1e4)  # while the nudge stays below 0.01 rad/s
                if lin.reason:  # grown 1e4 times within 4 periods: only where the radius is far above 1
                    assert rho > 5 and "grows too fast" in lin.reason, (p, q, rho, lin)
                    n_fast += 1
                    continue
                g = lin.per_period
                assert g <= rho * (1 + TOL), (p, q, rho, lin)  # nothing free grows faster than the radius
                if rho > 1.02:  # unstable: a nudge excites the growing mode, and it grows by rho
                    assert g > 1 and g >= rho * (1 - TOL), (p, q, rho, lin)
                    n_up += 1
                elif rho < 0.98:
                    assert g < 1, (p, q, rho, lin)
                    n_down += 1
    print(
        f"\nnudge on {len(arms)} arms at 2 poses: {n_up} unstable poses grow by rho, {n_down} stable ones decay, {n_fast} too fast to measure"
    )
    assert n_up >= 100 and n_down >= 100  # both sides of the model are tested


#: Chapter 3's run(ref, controller) as the hidden tests rebuild it: the arm with its joint limits, 5 s from the
#: reference's start under the joint PID with G, the run up to a divergence after one.
joint_run = importlib.import_module("instructor.hidden.03_task_space_trajectories").joint_run


def test_the_growth_after_B_entry_follows_the_model_on_200_arms(arms):
    tested = skipped = 0
    for p in arms:
        lin = linear_growth(joint_run(JointReference(TRAJECTORY_B, p), REPORT_GAINS_WITH_G, p), joint=1)
        if lin.reason:  # the run leaves the linear model too soon (Chapter 3 prints why)
            skipped += 1
            continue
        rho = loop_spectral_radius(lin.poses, WITH_G, p)  # the model's radius along the window
        if rho.min() > 1.02:
            assert rho.min() * (1 - TOL) <= lin.per_period <= rho.max() * (1 + TOL), (p, lin, rho.min(), rho.max())
            tested += 1
    print(f"\nB on {len(arms)} arms: {tested} unstable windows grow as the model says, {skipped} leave the model at once")
    assert tested >= 40 and skipped < len(arms) // 4


def _largest_root(k: float, g: float) -> float:
    """eq-outer-char: the task loop of one axis around an inner loop that removes a fraction k per period."""
    return float(np.abs(np.roots([1, -(2 - k - g * k / 2), 1 - k + g * k / 2])).max())


def test_the_outer_loop_limit_is_KP_T_2_on_200_arms(arms):
    for k in (0.1, 0.5, 1.0):  # the limit of the scalar loop, for any inner loop
        assert _largest_root(k, 1.8) < 1 < _largest_root(k, 2.2)
    for p in arms:
        goal = TRAJECTORY_A.positions[1]
        q_goal = ik(*goal, p)
        A = mass_matrix(q_goal, p)
        # the inner loop: P on the velocity error, K_P,joint = c a_jj / T; through the coupling of A its modes remove
        # c times the eigenvalues of A^-1 diag(A) per period: c is chosen so that the fastest removes a half
        c = 0.5 / np.linalg.eigvals(np.linalg.solve(A, np.diag(np.diag(A)))).real.max()
        inner = JointPID(PIDGains(Kp=(c * A[0, 0] / T, c * A[1, 1] / T)), gravity_compensation=True)
        assert loop_spectral_radius(q_goal, inner, p) < 1
        still = CubicTrajectory.rest_to_rest(goal, goal, 1.0)
        ratio = []
        for g in (1.8, 2.2):
            run = run_task_space(
                still, inner, TaskPIGains(Kp=(g / T, g / T), Ki=(0.0, 0.0)), params=p, q0=q_goal + [1e-4, -1e-4],
                t_end=1.0, joint_limits=False, on_failure="stop",
            )  # fmt: skip
            e = run.error[::10]
            ratio.append(e[80:100].max() / e[10:30].max() if run.completed else np.inf)
        assert ratio[0] < 1 < ratio[1], (p, ratio)  # decays below the limit, grows above it
