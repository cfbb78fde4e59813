"""Hidden tests of Chapter 4 (Task 4): the student's eq. 29 controller on random errors, gains and periods; the table of
Section 5 (its six runs along A: three inner loops, each with and without the student's task PI); one explanation."""

import numpy as np

from instructor.hidden.api import Item
from twolink.control import design_gains
from twolink.gains import (
    REPORT_GAINS_MODEL_FREE,
    REPORT_GAINS_WITH_G,
    REPORT_TASK_GAINS_MODEL_FREE,
    REPORT_TASK_GAINS_WITH_G,
    JointPID,
    TaskPIGains,
)
from twolink.reference import JointReference
from twolink.sim import simulate
from twolink.taskresult import TaskSpaceResult
from twolink.taskspace import TaskSpacePI, run_task_space
from twolink.trajectory import TRAJECTORY_A

NOTEBOOK = "04_task_space_pi"


def reference_commands(errors, v_refs, gains, period=0.01):
    """The package's eq. 29 stepped once per row: v_C (m/s), shape (n, 2)."""
    pi = TaskSpacePI(gains, period=period)
    return np.array([pi.step(*e, *v) for e, v in zip(np.asarray(errors, float), np.asarray(v_refs, float))]).reshape(-1, 2)


def random_cases(rng, n=6):
    """Random errors (up to 5 cm), reference velocities (up to 0.3 m/s), gains per axis and robot periods (2-20 ms)."""
    return [
        (
            rng.uniform(-0.05, 0.05, (40, 2)),
            rng.uniform(-0.3, 0.3, (40, 2)),
            TaskPIGains(Kp=tuple(rng.uniform(0.0, 100.0, 2)), Ki=tuple(rng.uniform(0.0, 20.0, 2))),
            float(rng.uniform(0.002, 0.02)),
        )
        for _ in range(n)
    ]


def long_cases(rng):
    """500 periods of a steady one-signed error: the integral must grow by e T every period, from zero for a new controller."""
    e = np.tile(rng.uniform(0.001, 0.01, 2), (500, 1))
    return [
        (e, np.zeros((500, 2)), REPORT_TASK_GAINS_MODEL_FREE, 0.01),
        (-e, np.zeros((500, 2)), REPORT_TASK_GAINS_MODEL_FREE, 0.002),
    ]


def table(arm):
    """The metrics of the chapter's table (Section 5), as its cells compute them: every run on ``arm`` (the notebook's
    P), the "designed" inner loop with the gains designed for it."""
    with_g = JointPID(REPORT_GAINS_WITH_G, gravity_compensation=True)
    model_free = JointPID(REPORT_GAINS_MODEL_FREE, gravity_compensation=False)
    designed = JointPID(design_gains(arm), gravity_compensation=True)
    ref = JointReference(TRAJECTORY_A, arm)
    rows = {}
    for name, inner in (("with G", with_g), ("model-free", model_free), ("designed", designed)):
        sim = simulate(ref.q0, 5.0, controller=inner, reference=ref, joint_limits=True, params=arm)
        rows[f"joint space only, {name}"] = TaskSpaceResult.from_joint_run(sim, ref).metrics()
    for name, inner, gains in (
        ("with G", with_g, REPORT_TASK_GAINS_WITH_G),
        ("model-free", model_free, REPORT_TASK_GAINS_MODEL_FREE),
        ("designed", designed, REPORT_TASK_GAINS_WITH_G),
    ):
        rows[f"task PI, {name}"] = run_task_space(TRAJECTORY_A, inner, TaskSpacePI(gains), params=arm).metrics()
    return rows


ITEMS = [
    Item(
        id="4.task_pi",
        points=3,
        describe="eq. 29 (TaskPI.step through task_pi_commands) on random errors, gains and robot periods (to 1e-9 relative)",
        function="task_pi_commands",
        cases=random_cases,
        expected=reference_commands,
        atol=1e-12,
        rtol=1e-9,
    ),
    Item(
        id="4.task_pi_integral",
        points=2,
        describe="eq. 29's running integral over 500 periods, restarted for each new controller (to 1e-9 relative)",
        function="task_pi_commands",
        cases=long_cases,
        expected=reference_commands,
        atol=1e-12,
        rtol=1e-9,
    ),
    Item(
        id="4.table",
        points=3,
        describe="Task 4's table along A: max, RMS and final error (m) and peak torque (N m) of the six runs, your TaskPI "
        "in the task-PI rows (to 1e-6 relative or 1 um)",
        variable="metrics",
        expected=table,
        atol=1e-6,
        rtol=1e-6,
    ),
    Item(
        id="4.why",
        points=2,
        describe="Task 4 explained: what task feedback buys with each inner loop, the larger final error with G, the gain choice",
        manual_cell="task4-why-table",
    ),
]
