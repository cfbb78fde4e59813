"""The numeric dynamics against two independent derivations and against conservation laws."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
import sympy as sp

from tests.conftest import random_params
from twolink import RobotParams
from twolink.dynamics import coriolis, energy, forward_dynamics, friction, gravity, mass_matrix
from twolink.symbolic import lambdify_dynamics


def inverse_dynamics(q, qd, qdd, p=None):
    """Joint torques tau = A qdd + B qd1 qd2 + C qd^2 + G + F qd (eq. 8 plus friction), from the package's terms."""
    return np.einsum("...ij,...j->...i", mass_matrix(q, p), qdd) + coriolis(q, qd, p) + gravity(q, p) + friction(qd, p)


@lru_cache(maxsize=1)
def lagrange_model():
    """An independent derivation: sympy.physics.mechanics' LagrangesMethod on two rigid bodies."""
    import sympy.physics.mechanics as me

    q1, q2 = me.dynamicsymbols("q1 q2")
    u1, u2 = me.dynamicsymbols("q1 q2", 1)
    L1, L2, m1, m2, rc1, rc2, I1, I2, g, t1, t2 = sp.symbols("L1 L2 m1 m2 rc1 rc2 I1 I2 g tau1 tau2")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", [q1, N.z])
    B = A.orientnew("B", "Axis", [q2, A.z])
    base = me.Point("O")
    base.set_vel(N, 0)
    P1 = base.locatenew("P1", rc1 * A.x)
    E = base.locatenew("E", L1 * A.x)
    P2 = E.locatenew("P2", rc2 * B.x)
    for pt in (P1, E, P2):
        pt.v2pt_theory(base, N, A) if pt is not P2 else pt.v2pt_theory(E, N, B)
    link1 = me.RigidBody("link1", P1, A, m1, (me.inertia(A, 0, 0, I1), P1))
    link2 = me.RigidBody("link2", P2, B, m2, (me.inertia(B, 0, 0, I2), P2))
    for body in (link1, link2):
        body._potential_energy = body.mass * g * body.masscenter.pos_from(base).dot(N.y)
    Lag = me.Lagrangian(N, link1, link2)
    forces = [(A, t1 * N.z - t2 * N.z), (B, t2 * N.z)]
    lm = me.LagrangesMethod(Lag, [q1, q2], forcelist=forces, frame=N)
    lm.form_lagranges_equations()
    M, F = lm.mass_matrix, lm.forcing
    syms = (q1, q2, u1, u2, L1, L2, m1, m2, rc1, rc2, I1, I2, g, t1, t2)
    return sp.lambdify(syms, M, "numpy"), sp.lambdify(syms, F, "numpy")


def lagrange_qdd(q, qd, tau, p: RobotParams):
    fM, fF = lagrange_model()
    args = (q[0], q[1], qd[0], qd[1], p.L1, p.L2, p.m1, p.m2, p.rc1, p.rc2, p.I1, p.I2, p.g, tau[0], tau[1])
    M, F = np.array(fM(*args), dtype=float), np.array(fF(*args), dtype=float).ravel()
    return np.linalg.solve(M, F - p.friction * np.asarray(qd))


def test_numeric_equals_symbolic_derivation(rng):
    f = lambdify_dynamics()
    for _ in range(200):
        p = random_params(rng)
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2)
        np.testing.assert_allclose(mass_matrix(q, p), f["A"](q, p), rtol=1e-12, atol=1e-12)
        cor = f["B"](q, p) * qd[0] * qd[1] + f["C"](q, p) @ (qd**2)
        np.testing.assert_allclose(coriolis(q, qd, p), cor, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(gravity(q, p), f["G"](q, p), rtol=1e-12, atol=1e-12)


def test_forward_dynamics_equals_independent_lagrangian(rng):
    for _ in range(200):
        p = random_params(rng)
        q, qd, tau = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(forward_dynamics(q, qd, tau, p), lagrange_qdd(q, qd, tau, p), rtol=1e-10, atol=1e-10)


def test_inverse_dynamics_round_trip_vectorised(rng):
    q, qd, qdd = rng.normal(size=(3, 50, 2))
    tau = inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(forward_dynamics(q, qd, tau), qdd, atol=1e-11)


def test_mass_matrix_symmetric_positive_definite(rng):
    A = mass_matrix(rng.uniform(-np.pi, np.pi, (500, 2)))
    np.testing.assert_array_equal(A[..., 0, 1], A[..., 1, 0])
    assert np.all(np.linalg.eigvalsh(A) > 0)


def test_christoffel_structure_skew_symmetry(rng):
    """dA/dt - 2 N(q, qd) is skew-symmetric, with N the Coriolis matrix built from the Christoffel symbols."""
    p = RobotParams()
    h = p.m2 * p.L1 * p.rc2
    for _ in range(50):
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        s2 = np.sin(q[1])
        Adot = np.array([[-2 * h * s2 * qd[1], -h * s2 * qd[1]], [-h * s2 * qd[1], 0.0]])
        Nmat = np.array([[-h * s2 * qd[1], -h * s2 * (qd[0] + qd[1])], [h * s2 * qd[0], 0.0]])
        np.testing.assert_allclose(Nmat @ qd, coriolis(q, qd, p), atol=1e-12)
        S = Adot - 2 * Nmat
        np.testing.assert_allclose(S, -S.T, atol=1e-12)


def test_gravity_is_gradient_of_potential(rng):
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 2)
        eps = 1e-6
        dV = [(energy(q + e, [0, 0])[1] - energy(q - e, [0, 0])[1]) / (2 * eps) for e in np.eye(2) * eps]
        np.testing.assert_allclose(gravity(q), dV, atol=1e-7)


def test_friction_opposes_motion():
    np.testing.assert_allclose(friction([2.0, -1.0]), [0.2, -0.1])


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0], [[0.0, 0.0, 0.0]], "abc"])
def test_bad_state_is_rejected(bad):
    from twolink.errors import ShapeError

    with pytest.raises(ShapeError):
        mass_matrix(bad)


def test_length_mismatch_leaves_only_the_elbow_weight_term(rng):
    """Chapter 1, eq-leftover: a plant with a different L1 differs in G by -g m2 dL1 cos q1 on joint 1 only."""
    from dataclasses import replace

    for _ in range(100):
        p = random_params(rng)
        plant = replace(p, L1=p.L1 * rng.uniform(1.0, 1.1))  # longer: rc1 stays on the link
        q = rng.uniform(-np.pi, np.pi, 2)
        expected = [-p.g * p.m2 * (plant.L1 - p.L1) * np.cos(q[0]), 0.0]
        np.testing.assert_allclose(gravity(q, p) - gravity(q, plant), expected, atol=1e-12)
