from __future__ import annotations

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
