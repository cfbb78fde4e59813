from __future__ import annotations

import numpy as np
import sympy as sp

from twolink.symbolic import derive


def test_derivation_matches_report_matrix_forms():
    e = derive()
    s = e.symbols
    L1, m2, rc2, q2 = s["L1"], s["m2"], s["rc2"], s["q2"]
    h = L1 * m2 * rc2 * sp.sin(q2)
    assert sp.simplify(e.B - sp.Matrix([-2 * h, 0])) == sp.zeros(2, 1)  # report eq. 13
    assert sp.simplify(e.C - sp.Matrix([[0, -h], [h, 0]])) == sp.zeros(2, 2)  # eq. 14
    G2 = s["g"] * m2 * rc2 * sp.cos(s["q1"] + q2)
    assert sp.simplify(e.G[1] - G2) == 0  # the correct tau2 gravity term (the report's eq. 17 slipped here)


def test_end_effector_transform_and_jacobian():
    e = derive()
    s = e.symbols
    q1, q2, L1, L2 = s["q1"], s["q2"], s["L1"], s["L2"]
    pos = e.transforms[-1][:3, 3]
    assert sp.simplify(pos[0] - (L1 * sp.cos(q1) + L2 * sp.cos(q1 + q2))) == 0  # eq. 26 has L2, not rc2
    assert sp.simplify(e.J_end[:2, :].det() - L1 * L2 * sp.sin(q2)) == 0


def test_step_by_step_equals_one_call_derive():
    """The chapter's cells call the step functions one by one; derive() chains them: same results."""
    from twolink import symbolic as s

    e = derive()
    T = s._chain_transforms(s.DH_TABLE)
    r = s._com_positions(T)
    J = s._com_jacobians(r, T)
    A = s.inertia_matrix(J)
    b = s._christoffel_symbols(A)
    B, C = s._coriolis_centrifugal(b)
    G = s.gravity_vector(s._potential_energy(r))
    zero = lambda M: sp.simplify(M) == sp.zeros(*M.shape)  # noqa: E731
    assert all(zero(a - b_) for a, b_ in zip(T, e.transforms))
    assert all(zero(a - b_) for a, b_ in zip(J, e.J_com))
    assert zero(A - e.A) and zero(B - e.B) and zero(C - e.C) and zero(G - e.G)
    assert all(sp.simplify(b[k] - e.christoffel[k]) == 0 for k in b)


def test_gravity_from_potential_equals_jacobian_form():
    """G = dV/dq (what derive uses) equals the weights mapped through the transposed COM Jacobians (report eq. 15)."""
    e = derive()
    s = e.symbols
    gvec = sp.Matrix([0, -s["g"], 0])
    G_jac = -(s["m1"] * e.J_com[0][:3, :].T * gvec + s["m2"] * e.J_com[1][:3, :].T * gvec)
    assert sp.simplify(G_jac - e.G) == sp.zeros(2, 1)


def test_kinetic_energy_from_velocities_equals_inertia_matrix():
    """T computed directly from the COM velocities (d r_c / dt) and the link spin rates equals q'^T A q' / 2."""
    e = derive()
    s = e.symbols
    t = sp.Symbol("t")
    f1, f2 = sp.Function("f1")(t), sp.Function("f2")(t)
    on_path = {s["q1"]: f1, s["q2"]: f2}
    back = {f1.diff(t): s["qd1"], f2.diff(t): s["qd2"], f1: s["q1"], f2: s["q2"]}
    v = [r.subs(on_path).diff(t).subs(back) for r in e.r_com]
    w = [s["qd1"], s["qd1"] + s["qd2"]]
    T_direct = sum(
        m * (vi.T * vi)[0] / 2 + inertia * wi**2 / 2 for vi, wi, m, inertia in zip(v, w, (s["m1"], s["m2"]), (s["I1"], s["I2"]))
    )
    qd = sp.Matrix([s["qd1"], s["qd2"]])
    assert sp.simplify(T_direct - (qd.T * e.A * qd)[0] / 2) == 0


def test_inertia_matrix_equals_independent_lagrangian(rng):
    """A(q) of the step-by-step derivation equals the mass matrix of sympy.physics.mechanics' LagrangesMethod."""
    from tests.conftest import random_params
    from tests.test_dynamics import lagrange_model
    from twolink.symbolic import lambdify_dynamics

    fM, _ = lagrange_model()
    f = lambdify_dynamics()
    for _ in range(50):
        p = random_params(rng)
        q = rng.uniform(-np.pi, np.pi, 2)
        args = (q[0], q[1], 0.0, 0.0, p.L1, p.L2, p.m1, p.m2, p.rc1, p.rc2, p.I1, p.I2, p.g, 0.0, 0.0)
        np.testing.assert_allclose(f["A"](q, p), np.array(fM(*args), dtype=float), rtol=1e-12, atol=1e-12)


def test_christoffel_symbols_of_a_generic_matrix():
    """The symbol formula on a matrix other than the arm's: b_{i,jk} is symmetric in j, k and matches a hand value."""
    from twolink.symbolic import _christoffel_symbols

    s = derive().symbols
    q1, q2 = s["q1"], s["q2"]
    A = sp.Matrix([[q2**2, q1 * q2], [q1 * q2, sp.sin(q1)]])
    b = _christoffel_symbols(A)
    assert all(sp.simplify(b[(i, j, k)] - b[(i, k, j)]) == 0 for i in (1, 2) for j in (1, 2) for k in (1, 2))
    # b_{1,22} = d a12/d q2 - 1/2 d a22/d q1 = q1 - cos(q1)/2
    assert sp.simplify(b[(1, 2, 2)] - (q1 - sp.cos(q1) / 2)) == 0


def test_chain_transforms_of_another_table():
    """_chain_transforms is not tied to the course's table: a single prismatic-like row shifts along X."""
    from twolink.symbolic import _chain_transforms

    a = sp.Symbol("a")
    (T,) = _chain_transforms(((a, 0, 0, 0),))
    assert T[:3, 3] == sp.Matrix([a, 0, 0])
