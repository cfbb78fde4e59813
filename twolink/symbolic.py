r"""Symbolic derivation of the equations of motion with sympy (Chapter 1).

The steps follow the course: DH table -> homogeneous transforms -> centre-of-mass positions ->
centre-of-mass Jacobians -> inertia matrix :math:`A = \sum_i m_i J_{v_i}^T J_{v_i} + J_{\omega_i}^T I_i J_{\omega_i}`
-> Christoffel symbols :math:`b_{i,jk} = \tfrac12 (a_{ijk} + a_{ikj} - a_{jki})` -> :math:`B, C`
-> :math:`G = \sum_i J_{v_i}^T (-m_i g \hat Y_0)`.

Examples
--------
>>> eom = derive()
>>> sp.simplify(eom.A[1, 1] - (eom.symbols["m2"] * eom.symbols["rc2"] ** 2 + eom.symbols["I2"]))
0
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

__all__ = ["DH_TABLE", "dh_transform", "EquationsOfMotion", "derive", "lambdify_dynamics", "latex", "LATEX_NAMES"]

q1, q2, qd1, qd2 = sp.symbols("q1 q2 qd1 qd2", real=True)
L1, L2, m1, m2, rc1, rc2, I1, I2, g = sp.symbols("L1 L2 m1 m2 rc1 rc2 I1 I2 g", positive=True)
SYMBOLS = {s.name: s for s in (q1, q2, qd1, qd2, L1, L2, m1, m2, rc1, rc2, I1, I2, g)}

#: The report's DH table (Craig's modified convention): rows ``(a_{i-1}, alpha_{i-1}, d_i, theta_i)``
#: for frames 1, 2, 3 and E (3 and E only align the end-effector frame).
DH_TABLE = (
    (0, 0, 0, q1),
    (L1, 0, 0, q2),
    (L2, 0, 0, sp.pi / 2),
    (0, sp.pi / 2, 0, 0),
)


def dh_transform(a, alpha, d, theta) -> sp.Matrix:
    r"""Homogeneous transform :math:`{}^{i-1}_{i}T` of Craig's (modified) DH convention.

    :math:`{}^{i-1}_{i}T = R_x(\alpha_{i-1})\, D_x(a_{i-1})\, R_z(\theta_i)\, D_z(d_i)`.

    Parameters
    ----------
    a, alpha, d, theta : sympy expressions or numbers
        :math:`a_{i-1}, \alpha_{i-1}, d_i, \theta_i` of one DH row.

    Examples
    --------
    >>> dh_transform(0, 0, 0, q1)[:2, :2]
    Matrix([
    [cos(q1), -sin(q1)],
    [sin(q1),  cos(q1)]])
    """
    ct, st, ca, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1],
        ]
    )


@dataclass(frozen=True)
class EquationsOfMotion:
    """The symbolic pieces of :math:`\\tau = A\\ddot q + B\\dot q_1\\dot q_2 + C[\\dot q_1^2, \\dot q_2^2]^T + G`.

    Attributes
    ----------
    transforms : tuple of sympy.Matrix
        :math:`{}^0_1T, {}^0_2T, {}^0_3T, {}^0_ET`.
    r_com : tuple of sympy.Matrix
        Centre-of-mass positions in frame {0}.
    J_com : tuple of sympy.Matrix
        6x2 COM Jacobians (linear rows 0-2, angular rows 3-5).
    J_end : sympy.Matrix
        6x2 end-effector Jacobian.
    A, B, C, G : sympy.Matrix
        Inertia matrix, Coriolis vector, centrifugal matrix, gravity vector.
    christoffel : dict
        ``(i, j, k) -> b_{i,jk}`` (1-based).
    symbols : dict
        Name -> sympy symbol.

    Examples
    --------
    >>> derive().B.shape
    (2, 1)
    """

    transforms: tuple  # 0_1T, 0_2T, 0_3T, 0_ET
    r_com: tuple  # COM positions in frame 0 (3-vectors)
    J_com: tuple  # 6x2 COM Jacobians (linear rows 0-2, angular rows 3-5)
    J_end: sp.Matrix  # 6x2 end-effector Jacobian
    A: sp.Matrix
    christoffel: dict  # (i, j, k) -> b_{i,jk}, 1-based
    B: sp.Matrix  # 2x1
    C: sp.Matrix  # 2x2
    G: sp.Matrix  # 2x1
    symbols: dict

    def tau(self) -> sp.Matrix:
        """Joint torques as functions of ``q, qd, qdd`` (no friction)."""
        qdd1, qdd2 = sp.symbols("qdd1 qdd2", real=True)
        return sp.simplify(self.A * sp.Matrix([qdd1, qdd2]) + self.B * qd1 * qd2 + self.C * sp.Matrix([qd1**2, qd2**2]) + self.G)


@lru_cache(maxsize=1)
def derive() -> EquationsOfMotion:
    """Derive the equations of motion step by step (cached: about a second the first time)."""
    T = sp.eye(4)
    transforms = []
    for row in DH_TABLE:
        T = sp.simplify(T * dh_transform(*row))
        transforms.append(T)
    T01, T02 = transforms[0], transforms[1]
    # centres of mass on the links' x axes
    r1 = (T01 * sp.Matrix([rc1, 0, 0, 1]))[:3, 0]
    r2 = sp.simplify((T02 * sp.Matrix([rc2, 0, 0, 1]))[:3, 0])
    r_end = sp.simplify(transforms[-1][:3, 3])
    qs = sp.Matrix([q1, q2])
    z = sp.Matrix([0, 0, 1])
    Jw1 = sp.Matrix.hstack(z, sp.zeros(3, 1))
    Jw2 = sp.Matrix.hstack(z, z)
    Jv1, Jv2, Jve = r1.jacobian(qs), r2.jacobian(qs), r_end.jacobian(qs)
    Ic1, Ic2 = sp.diag(0, 0, I1), sp.diag(0, 0, I2)
    A = sp.simplify(m1 * Jv1.T * Jv1 + Jw1.T * Ic1 * Jw1 + m2 * Jv2.T * Jv2 + Jw2.T * Ic2 * Jw2)
    A = A.applyfunc(lambda e: sp.collect(sp.expand(e), m2))
    b = {}
    for i in range(2):
        for j in range(2):
            for k in range(2):
                b[(i + 1, j + 1, k + 1)] = sp.simplify(
                    sp.Rational(1, 2) * (sp.diff(A[i, j], qs[k]) + sp.diff(A[i, k], qs[j]) - sp.diff(A[j, k], qs[i]))
                )
    B = sp.Matrix([2 * b[(1, 1, 2)], 2 * b[(2, 1, 2)]])
    C = sp.Matrix([[b[(1, 1, 1)], b[(1, 2, 2)]], [b[(2, 1, 1)], b[(2, 2, 2)]]])
    gvec = sp.Matrix([0, -g, 0])
    G = sp.simplify(-(m1 * Jv1.T * gvec + m2 * Jv2.T * gvec))
    return EquationsOfMotion(
        transforms=tuple(transforms),
        r_com=(r1, r2),
        J_com=(sp.Matrix.vstack(Jv1, Jw1), sp.Matrix.vstack(Jv2, Jw2)),
        J_end=sp.Matrix.vstack(Jve, Jw2),
        A=A,
        christoffel=b,
        B=B,
        C=C,
        G=G,
        symbols=SYMBOLS,
    )


def lambdify_dynamics():
    """Numerical functions ``A(q, p), B(q, p), C(q, p), G(q, p)`` made from the symbolic result.

    ``p`` is a :class:`twolink.RobotParams`. Used by the tests to check :mod:`twolink.dynamics`.

    Examples
    --------
    >>> from twolink import RobotParams
    >>> f = lambdify_dynamics()
    >>> f["G"]([0.0, 0.0], RobotParams()).round(6)
    array([22.54,  2.94])
    """
    import numpy as np

    eom = derive()
    args = (q1, q2, L1, L2, m1, m2, rc1, rc2, I1, I2, g)
    funcs = {name: sp.lambdify(args, getattr(eom, name), "numpy") for name in ("A", "B", "C", "G")}

    def wrap(fn, flat):
        def call(q, p):
            out = np.array(fn(q[0], q[1], p.L1, p.L2, p.m1, p.m2, p.rc1, p.rc2, p.I1, p.I2, p.g), dtype=float)
            return out.ravel() if flat else out

        return call

    return {name: wrap(fn, name in ("B", "G")) for name, fn in funcs.items()}


#: How the symbols are typeset in the book.
LATEX_NAMES = {
    q1: "q_1",
    q2: "q_2",
    qd1: r"\dot q_1",
    qd2: r"\dot q_2",
    L1: "L_1",
    L2: "L_2",
    m1: "m_1",
    m2: "m_2",
    rc1: "r_{c1}",
    rc2: "r_{c2}",
    I1: "I_1",
    I2: "I_2",
    g: "g",
}


def latex(expr) -> str:
    r"""LaTeX of a sympy expression with the book's symbol names (``rc1`` -> :math:`r_{c1}`, ...).

    Parameters
    ----------
    expr : sympy expression or Matrix

    Examples
    --------
    >>> latex(rc2 * sp.cos(q1 + q2))
    'r_{c2} \\cos{\\left(q_1 + q_2 \\right)}'
    """
    return sp.latex(expr, symbol_names=LATEX_NAMES)
