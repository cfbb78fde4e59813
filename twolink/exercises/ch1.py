"""Exercises of Chapter 1 (registered on import of :mod:`twolink.exercises`).

Numeric ones (1.1-1.3) are computed for the arm the reader's answer is for (``check(id, answer, p)``; by
default the course's). Code ones (1.4-1.6) are checked on random poses of the course's arm and of random arms.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import dynamics, sim
from ..params import RobotParams
from ._base import arm, register


def _gravity_45(p: RobotParams, angle: float = np.radians(45.0), elbow: bool = True):
    """G of the arm p at q = (45 deg, 0); ``angle`` what went into the cosines; without the elbow term if not ``elbow``."""
    c = np.cos(angle)
    g2 = p.g * p.m2 * p.rc2 * c
    return np.array([p.g * (p.m1 * p.rc1 + (p.m2 * p.L1 if elbow else 0.0)) * c + g2, g2])


def _energy_change(p: RobotParams, friction: bool) -> float:
    p = p if friction else replace(p, friction=0.0)
    res = sim.simulate((0.0, 0.0), 5.0, params=p)
    T, V = dynamics.energy(res.q, res.qd, p)
    return float((T[0] + V[0]) - (T[-1] + V[-1]))


def _leftover(p: RobotParams):
    """eq-leftover at q = (0, 0) on the arm p: the model's G minus the plant's (L1 0.5 % longer)."""
    return dynamics.gravity([0.0, 0.0], p) - dynamics.gravity([0.0, 0.0], replace(p, L1=1.005 * p.L1))


def _pose_and_arm(rng):
    return rng.uniform(-np.pi, np.pi, 2), arm(rng)


def _dynamics_functions():
    from .. import symbolic

    d = dynamics  # (their compiled copies, twolink._core.accel and what calls it, are forbidden with them)
    package = (d.mass_matrix, d.coriolis, d.gravity, d.forward_dynamics, d.energy, symbolic.lambdify_dynamics)
    return (*package, *symbolic.lambdify_dynamics().values())


def _centrifugal():
    from ..symbolic import lambdify_dynamics

    return lambdify_dynamics()["C"]


def _no_elbow(q, p):
    return dynamics.gravity(q, p) - np.array([p.g * p.m2 * p.L1 * np.cos(q[0]), 0.0])


register(
    "1.1",
    "gravity torques at q = (45, 0) deg",
    "[G1, G2] in N m",
    _gravity_45,
    atol=1e-3,
    rtol=1e-3,
    hint="G is the gradient of the potential energy: which centre-of-mass heights change when q1 turns, and when q2 "
    "turns? Link 2's weight hangs on link 1 too, and np.cos takes radians.",
    mistakes=lambda p: {
        "45 went into the cosine as 45 rad: np.cos takes radians (np.radians(45))": _gravity_45(p, angle=45.0),
        "G2 is right, but link 2's weight acting at the elbow is missing from G1": _gravity_45(p, elbow=False),
    },
)
register(
    "1.2",
    "energy dissipated by friction in the 5 s free swing",
    "one number in J (positive: the energy lost)",
    lambda p: _energy_change(p, True),
    rtol=1e-3,
    hint="With no torque, friction is the only force that does work: compare T + V at the first and the last sample of "
    "the swing of Task 1a.",
    mistakes=lambda p: {
        "that is the change of T + V of the frictionless run (`ideal`), which friction cannot drain: use the run `free` of "
        "Task 1a": _energy_change(p, False),
    },
)
register(
    "1.3",
    "torque error of the gravity model when L1 is 0.5 % longer, at q = (0, 0)",
    "[joint 1, joint 2] in N m, the model's G minus the plant's, as in eq. (eq-leftover)",
    _leftover,
    atol=1e-6,
    rtol=1e-3,
    hint="Which terms of G contain L1? Evaluate only their difference between the two arms.",
    mistakes=lambda p: {"that is the plant minus the model; eq. (eq-leftover) takes the model minus the plant": -_leftover(p)},
)
register(
    "1.4",
    "the inertia matrix A(q) from the centre-of-mass Jacobians",
    "inertia_matrix(q, p) -> A, a 2 x 2 array (kg m^2), q in rad",
    "dynamics.mass_matrix",
    atol=1e-9,
    rtol=1e-9,
    hint="Each link adds a translational part, its mass times Jv^T Jv, and a rotational part, its inertia times "
    "Jw^T Jw; in the plane only the Z row of Jw is not zero.",
    mistakes=lambda: {
        "the rotational terms I_i J_wi^T J_wi are missing": lambda q, p: dynamics.mass_matrix(q, replace(p, I1=0.0, I2=0.0))
    },
    cases=_pose_and_arm,
    forbidden=_dynamics_functions,
)
register(
    "1.5",
    "the centrifugal matrix C(q) from the Christoffel symbols of A(q)",
    "centrifugal_matrix(q, p) -> C, a 2 x 2 array (kg m^2), q in rad (dynamics.mass_matrix may be used)",
    _centrifugal,
    atol=1e-6,
    rtol=1e-6,
    hint="C collects the symbols b_{i,jj}: row i is the joint whose torque it is, column j the joint whose speed is "
    "squared. Each symbol needs three derivatives of A.",
    cases=_pose_and_arm,
    forbidden=lambda: tuple(f for f in _dynamics_functions() if f is not dynamics.mass_matrix),
    allowed=lambda: (dynamics.mass_matrix,),
)
register(
    "1.6",
    "the gravity vector G(q) as the gradient of the potential energy",
    "gravity_torques(q, p) -> G, an array of 2 (N m), q in rad, gravity along -Y0",
    "dynamics.gravity",
    atol=1e-6,
    rtol=1e-6,
    hint="Write the potential energy from the heights of the two centres of mass first, then differentiate it "
    "with respect to each joint angle.",
    mistakes=lambda: {"link 2's weight acting at the elbow (through link 1) is missing from G1": _no_elbow},
    cases=_pose_and_arm,
    forbidden=_dynamics_functions,
)
