"""Hidden tests of Chapter 1 (Task 1): the derivation's A(q) and G(q) on other arms, the runs of Tasks 1a-1c on the
student's arm (the free swing, the arm held by G(q), the drift with the plant's L1 0.5 % longer and its leftover
torque), one explanation.

A(q) and G(q) are asked for derived by hand: besides the functions themselves, the cells that derive them (every code
cell up to the one after which both mass_matrix and gravity_vector are defined, and any later cell that rebinds what
they read) may call no function of twolink.symbolic or twolink.dynamics (:data:`DERIVATION`, what those call into
the compiled kernels included); symbolic.latex, which only typesets, is allowed."""

from dataclasses import replace

import numpy as np

from instructor.hidden.api import Item
from instructor.hidden.arms import random_arm
from twolink import dynamics, symbolic
from twolink.gains import gravity_compensation
from twolink.sim import simulate

NOTEBOOK = "01_equations_of_motion"


#: The package's derivation and model: every function defined in twolink.symbolic and twolink.dynamics, public or
#: private (the derivation's steps), but latex (typesetting), and the one method of its result (EquationsOfMotion.tau).
DERIVATION = (
    *(
        f
        for m in (symbolic, dynamics)
        for n, f in vars(m).items()
        if n != "latex" and callable(f) and not isinstance(f, type) and getattr(f, "__module__", None) == m.__name__
    ),
    symbolic.EquationsOfMotion.tau,
)

RUN_TOL = dict(atol=1e-9, rtol=1e-6)  # the runs: the same simulate on the same arm, to 1e-6 relative


def plant_of(arm):
    """Task 1c's plant: the model ``arm`` with L1 0.5 % longer, as the chapter's drift(dL1_mm) builds it."""
    return replace(arm, L1=arm.L1 + 1e3 * (1.005 * arm.L1 - arm.L1) / 1e3)


def poses(rng, n=6):
    """Random joint angles (rad) of random arms: the student's function must hold for any arm, not only the course's."""
    return [(rng.uniform(-np.pi, np.pi, 2), random_arm(rng)) for _ in range(n)]


ITEMS = [
    Item(
        id="1.mass_matrix",
        points=2,
        describe="the inertia matrix A(q) of the derivation, on random poses of other arms (to 1e-6 relative); derived by hand:"
        " the cells up to mass_matrix and gravity_vector call nothing of twolink.symbolic or twolink.dynamics",
        function="mass_matrix",
        cases=poses,
        expected=lambda q, p: dynamics.mass_matrix(q, p),
        atol=1e-9,
        rtol=1e-6,
        # the numeric A, what computes with it, and the package's derivation (symbolic.derive and its steps)
        reference=(dynamics.mass_matrix, dynamics.forward_dynamics, symbolic.lambdify_dynamics, symbolic.derive),
        by_hand="A(q)",
        cell_reference=DERIVATION,
    ),
    Item(
        id="1.gravity_vector",
        points=2,
        describe="the gravity torques G(q) of the derivation, on random poses of other arms (to 1e-6 relative); derived by hand,"
        " as A(q)",
        function="gravity_vector",
        cases=poses,
        expected=lambda q, p: dynamics.gravity(q, p),
        atol=1e-9,
        rtol=1e-6,
        reference=(dynamics.gravity, gravity_compensation, symbolic.lambdify_dynamics, symbolic.derive),
        by_hand="G(q)",
        cell_reference=DERIVATION,
    ),
    Item(
        id="1.free",
        points=1,
        describe="Task 1a: the free swing, 5 s from rest at q = (0, 0) with no torque, on your arm (the SimResult, to 1e-6 relative)",
        variable="free",
        expected=lambda arm: simulate((0.0, 0.0), 5.0, params=arm),
        **RUN_TOL,
    ),
    Item(
        id="1.held",
        points=1,
        describe="Task 1b: the arm held by tau = G(q) of your arm, 5 s from rest at q = (0, 0) (the SimResult, to 1e-6 relative)",
        variable="held",
        expected=lambda arm: simulate((0.0, 0.0), 5.0, controller=gravity_compensation(arm), params=arm),
        **RUN_TOL,
    ),
    Item(
        id="1.drift_run",
        points=1,
        describe="Task 1c: the drift under G(q) of your arm when the plant's L1 is 0.5 % longer (the SimResult, to 1e-6 relative)",
        variable="drift_run",
        expected=lambda arm: simulate((0.0, 0.0), 5.0, controller=gravity_compensation(arm), params=arm, plant=plant_of(arm)),
        **RUN_TOL,
    ),
    Item(
        id="1.tau_e0",
        points=1,
        describe="Task 1c: the leftover torque at q = 0 when the plant's L1 is 0.5 % longer (N m), on your arm (within 0.01 %)",
        variable="tau_e0",
        expected=lambda arm: dynamics.gravity([0.0, 0.0], arm) - dynamics.gravity([0.0, 0.0], plant_of(arm)),
        atol=1e-6,
        rtol=1e-4,
    ),
    Item(
        id="1.why",
        points=2,
        describe="Task 1c explained: the leftover torque, why the drift speeds up, the coupling to joint 2",
        manual_cell="task1c-why",
    ),
]
