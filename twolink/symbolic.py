r"""Symbolic derivation of the equations of motion with sympy (Chapter 1), one function per step.

The steps follow the course, and Chapter 1 calls them one by one:

1. :data:`DH_TABLE` and :func:`_dh_transform` -> :func:`_chain_transforms` (:math:`{}^0_iT`);
2. :func:`_com_positions` (centres of mass in frame {0});
3. :func:`_com_jacobians` (:math:`J_{v_i}` and :math:`J_{\omega_i}`);
4. :func:`inertia_matrix`: :math:`A = \sum_i m_i J_{v_i}^T J_{v_i} + J_{\omega_i}^T I_i J_{\omega_i}`;
5. :func:`_christoffel_symbols`: :math:`b_{i,jk} = \tfrac12 (a_{ijk} + a_{ikj} - a_{jki})`;
6. :func:`_coriolis_centrifugal`: :math:`B` and :math:`C` from the symbols;
7. :func:`_potential_energy` and :func:`gravity_vector`: :math:`G = \partial V / \partial q`.

:func:`derive` chains the same functions in one call (cached) and returns an
:class:`EquationsOfMotion`. The tests compare it with the steps, with an independent
``sympy.physics.mechanics`` Lagrangian derivation and with :mod:`twolink.dynamics`.

Examples
--------
>>> eom = derive()
>>> sp.simplify(eom.A[1, 1] - (eom.symbols["m2"] * eom.symbols["rc2"] ** 2 + eom.symbols["I2"]))
0
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

__all__ = [
    "DH_TABLE",
    "inertia_matrix",
    "gravity_vector",
    "EquationsOfMotion",
    "derive",
    "lambdify_dynamics",
    "latex",
]

q1, q2, qd1, qd2 = sp.symbols("q1 q2 qd1 qd2", real=True)
L1, L2, m1, m2, rc1, rc2, I1, I2, g = sp.symbols("L1 L2 m1 m2 rc1 rc2 I1 I2 g", positive=True)
_SYMBOLS = {s.name: s for s in (q1, q2, qd1, qd2, L1, L2, m1, m2, rc1, rc2, I1, I2, g)}
_Q = sp.Matrix([q1, q2])

#: The report's DH table (Craig's modified convention): rows ``(a_{i-1}, alpha_{i-1}, d_i, theta_i)``
#: for frames 1, 2, 3 and E (3 and E only align the end-effector frame).
DH_TABLE = (
    (0, 0, 0, q1),
    (L1, 0, 0, q2),
    (L2, 0, 0, sp.pi / 2),
    (0, sp.pi / 2, 0, 0),
)


def _dh_transform(a, alpha, d, theta) -> sp.Matrix:
    r"""Homogeneous transform :math:`{}^{i-1}_{i}T` of Craig's (modified) DH convention.

    :math:`{}^{i-1}_{i}T = R_x(\alpha_{i-1})\, D_x(a_{i-1})\, R_z(\theta_i)\, D_z(d_i)`.

    Parameters
    ----------
    a, alpha, d, theta : sympy expressions or numbers
        :math:`a_{i-1}, \alpha_{i-1}, d_i, \theta_i` of one DH row.

    Examples
    --------
    >>> _dh_transform(0, 0, 0, q1)[:2, :2]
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


def _chain_transforms(table=DH_TABLE) -> tuple:
    r"""The transforms :math:`{}^0_iT = {}^0_1T\,{}^1_2T \cdots {}^{i-1}_iT` of every row of a DH table.

    Parameters
    ----------
    table : sequence of 4-tuples
        DH rows ``(a_{i-1}, alpha_{i-1}, d_i, theta_i)``; default :data:`DH_TABLE`.

    Returns
    -------
    tuple of sympy.Matrix
        One 4x4 transform from frame {0} per row (for the course: :math:`{}^0_1T, {}^0_2T, {}^0_3T, {}^0_ET`).

    Examples
    --------
    >>> T01, T02, T03, T0E = _chain_transforms()
    >>> T02[:2, 3].T
    Matrix([[L1*cos(q1), L1*sin(q1)]])
    """
    T, out = sp.eye(4), []
    for row in table:
        T = sp.simplify(T * _dh_transform(*row))
        out.append(T)
    return tuple(out)


def _com_positions(transforms) -> tuple:
    r"""Centre-of-mass positions in frame {0}: :math:`r_{ci} = {}^0_iT\,[r_{ci}, 0, 0, 1]^T` (on link i's X axis).

    Parameters
    ----------
    transforms : sequence of sympy.Matrix
        :math:`{}^0_1T, {}^0_2T, \ldots` from :func:`_chain_transforms` (the first two are used).

    Returns
    -------
    tuple of sympy.Matrix
        ``(r_c1, r_c2)``, 3-vectors.

    Examples
    --------
    >>> r1, r2 = _com_positions(_chain_transforms())
    >>> r2[0]
    L1*cos(q1) + rc2*cos(q1 + q2)
    """
    return tuple(sp.simplify((T * sp.Matrix([rc, 0, 0, 1]))[:3, 0]) for T, rc in zip(transforms[:2], (rc1, rc2)))


def _angular_jacobian(transforms, link: int) -> sp.Matrix:
    """3x2 angular-velocity Jacobian of link ``link`` (1-based): joint j <= link turns it about Z_j."""
    cols = [transforms[j][:3, 2] if j < link else sp.zeros(3, 1) for j in range(2)]
    return sp.Matrix.hstack(*cols)


def _com_jacobians(r_com, transforms) -> tuple:
    r"""The 6x2 centre-of-mass Jacobians :math:`[J_{v_i}; J_{\omega_i}]` of both links.

    :math:`J_{v_i} = \partial r_{ci} / \partial q`; column j of :math:`J_{\omega_i}` is the joint axis
    :math:`\hat Z_j` (third column of :math:`{}^0_jT`) for the joints j <= i that move link i, else zero.

    Parameters
    ----------
    r_com : pair of sympy.Matrix
        Centre-of-mass positions from :func:`_com_positions`.
    transforms : sequence of sympy.Matrix
        :math:`{}^0_1T, {}^0_2T, \ldots` from :func:`_chain_transforms`.

    Returns
    -------
    tuple of sympy.Matrix
        ``(J_c1, J_c2)``, each 6x2 (linear rows 0-2, angular rows 3-5).

    Examples
    --------
    >>> T = _chain_transforms()
    >>> J1, J2 = _com_jacobians(_com_positions(T), T)
    >>> J1[:2, :]
    Matrix([
    [-rc1*sin(q1), 0],
    [ rc1*cos(q1), 0]])
    """
    return tuple(sp.Matrix.vstack(r.jacobian(_Q), _angular_jacobian(transforms, i + 1)) for i, r in enumerate(r_com))


def _end_effector_jacobian(transforms) -> sp.Matrix:
    r"""The 6x2 end-effector Jacobian (linear rows: :math:`\partial p_E / \partial q`, :math:`p_E` the last column of :math:`{}^0_ET`).

    Parameters
    ----------
    transforms : sequence of sympy.Matrix
        From :func:`_chain_transforms`; the last one is :math:`{}^0_ET`.

    Examples
    --------
    >>> J = _end_effector_jacobian(_chain_transforms())
    >>> sp.simplify(J[:2, :].det())
    L1*L2*sin(q2)
    """
    p_end = sp.simplify(transforms[-1][:3, 3])
    return sp.Matrix.vstack(p_end.jacobian(_Q), _angular_jacobian(transforms, 2))


def inertia_matrix(J_com) -> sp.Matrix:
    r"""Inertia matrix :math:`A(q) = \sum_i m_i J_{v_i}^T J_{v_i} + J_{\omega_i}^T I_{ci} J_{\omega_i}`.

    :math:`I_{ci} = \operatorname{diag}(0, 0, I_i)` about the centre of mass (the course sets
    :math:`I_{xx} = I_{yy} = 0`).

    Parameters
    ----------
    J_com : pair of sympy.Matrix
        The 6x2 COM Jacobians from :func:`_com_jacobians`.

    Returns
    -------
    sympy.Matrix
        2x2, symmetric; each entry collected in :math:`m_2`.

    Examples
    --------
    >>> T = _chain_transforms()
    >>> A = inertia_matrix(_com_jacobians(_com_positions(T), T))
    >>> A[1, 1]
    I2 + m2*rc2**2
    """
    A = sp.zeros(2, 2)
    for J, m, inertia in zip(J_com, (m1, m2), (I1, I2)):
        Jv, Jw = J[:3, :], J[3:, :]
        A += m * Jv.T * Jv + Jw.T * sp.diag(0, 0, inertia) * Jw
    return sp.simplify(A).applyfunc(lambda e: sp.collect(sp.expand(e), m2))


def _christoffel_symbols(A) -> dict:
    r"""Christoffel symbols of the first kind, :math:`b_{i,jk} = \tfrac12 (a_{ijk} + a_{ikj} - a_{jki})`, :math:`a_{ijk} = \partial a_{ij}/\partial q_k`.

    Parameters
    ----------
    A : sympy.Matrix
        The 2x2 inertia matrix (:func:`inertia_matrix`).

    Returns
    -------
    dict
        ``(i, j, k) -> b_{i,jk}`` with 1-based indices (eight entries).

    Examples
    --------
    >>> b = _christoffel_symbols(derive().A)
    >>> b[(2, 1, 1)]
    L1*m2*rc2*sin(q2)
    """
    return {
        (i + 1, j + 1, k + 1): sp.simplify(
            sp.Rational(1, 2) * (sp.diff(A[i, j], _Q[k]) + sp.diff(A[i, k], _Q[j]) - sp.diff(A[j, k], _Q[i]))
        )
        for i, j, k in itertools.product(range(2), repeat=3)
    }


def _coriolis_centrifugal(christoffel) -> tuple:
    r"""The Coriolis vector :math:`B` and the centrifugal matrix :math:`C` (report eqs. 13-14) from the Christoffel symbols.

    :math:`B = [2 b_{1,12}, 2 b_{2,12}]^T` multiplies :math:`\dot q_1 \dot q_2`;
    :math:`C = \begin{pmatrix} b_{1,11} & b_{1,22} \\ b_{2,11} & b_{2,22} \end{pmatrix}` multiplies
    :math:`[\dot q_1^2, \dot q_2^2]^T`.

    Parameters
    ----------
    christoffel : dict
        ``(i, j, k) -> b_{i,jk}`` from :func:`_christoffel_symbols`.

    Returns
    -------
    (sympy.Matrix, sympy.Matrix)
        ``B`` (2x1) and ``C`` (2x2).

    Examples
    --------
    >>> B, C = _coriolis_centrifugal(_christoffel_symbols(derive().A))
    >>> B.T
    Matrix([[-2*L1*m2*rc2*sin(q2), 0]])
    """
    b = christoffel
    B = sp.Matrix([2 * b[(1, 1, 2)], 2 * b[(2, 1, 2)]])
    C = sp.Matrix([[b[(1, 1, 1)], b[(1, 2, 2)]], [b[(2, 1, 1)], b[(2, 2, 2)]]])
    return B, C


def _potential_energy(r_com) -> sp.Expr:
    r"""Potential energy :math:`V = g \sum_i m_i\, y_{ci}` (gravity along :math:`-Y_0`; :math:`V = 0` on :math:`X_0`).

    Parameters
    ----------
    r_com : pair of sympy.Matrix
        Centre-of-mass positions from :func:`_com_positions`.

    Examples
    --------
    >>> _potential_energy(_com_positions(_chain_transforms()))
    g*(m1*rc1*sin(q1) + m2*(L1*sin(q1) + rc2*sin(q1 + q2)))
    """
    return g * (m1 * r_com[0][1] + m2 * r_com[1][1])


def gravity_vector(V) -> sp.Matrix:
    r"""Gravity torques :math:`G(q) = \partial V / \partial q` (report eq. 15).

    Parameters
    ----------
    V : sympy expression
        Potential energy as a function of :math:`q_1, q_2` (:func:`_potential_energy`).

    Returns
    -------
    sympy.Matrix
        2x1.

    Examples
    --------
    >>> gravity_vector(_potential_energy(_com_positions(_chain_transforms())))[1]
    g*m2*rc2*cos(q1 + q2)
    """
    return sp.simplify(sp.Matrix([V]).jacobian(_Q).T)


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
    V : sympy expression
        Potential energy.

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
    V: sp.Expr = sp.S.Zero

    def tau(self) -> sp.Matrix:
        """Joint torques as functions of ``q, qd, qdd`` (no friction).

        Examples
        --------
        >>> derive().tau().shape
        (2, 1)
        """
        qdd1, qdd2 = sp.symbols("qdd1 qdd2", real=True)
        return sp.simplify(self.A * sp.Matrix([qdd1, qdd2]) + self.B * qd1 * qd2 + self.C * sp.Matrix([qd1**2, qd2**2]) + self.G)


@lru_cache(maxsize=1)
def derive() -> EquationsOfMotion:
    """The whole derivation in one call: the step functions of this module chained (cached; about a second the first time).

    Examples
    --------
    >>> eom = derive()
    >>> eom.G[1]
    g*m2*rc2*cos(q1 + q2)
    """
    transforms = _chain_transforms(DH_TABLE)
    r_com = _com_positions(transforms)
    J_com = _com_jacobians(r_com, transforms)
    A = inertia_matrix(J_com)
    b = _christoffel_symbols(A)
    B, C = _coriolis_centrifugal(b)
    V = _potential_energy(r_com)
    return EquationsOfMotion(
        transforms=transforms,
        r_com=r_com,
        J_com=J_com,
        J_end=_end_effector_jacobian(transforms),
        A=A,
        christoffel=b,
        B=B,
        C=C,
        G=gravity_vector(V),
        symbols=_SYMBOLS,
        V=V,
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

    def numeric(name):
        fn = sp.lambdify(args, getattr(eom, name), "numpy")

        def call(q, p):
            out = np.array(fn(q[0], q[1], p.L1, p.L2, p.m1, p.m2, p.rc1, p.rc2, p.I1, p.I2, p.g), dtype=float)
            return out.ravel() if name in ("B", "G") else out

        return call

    return {name: numeric(name) for name in ("A", "B", "C", "G")}


#: How the symbols are typeset in the book: ``q1`` as :math:`q_1`, ``qd1`` as :math:`\dot q_1`, ``rc1`` as
#: :math:`r_{c1}`, ``L1``, ``m1``, ``I1`` with their index as a subscript; ``g`` as it is.
_LATEX_NAMES = {g: "g"} | {
    _SYMBOLS[f"{name}{j}"]: tex.format(j)
    for name, tex in (("q", "q_{}"), ("qd", r"\dot q_{}"), ("L", "L_{}"), ("m", "m_{}"), ("rc", "r_{{c{}}}"), ("I", "I_{}"))
    for j in (1, 2)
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
    return sp.latex(expr, symbol_names=_LATEX_NAMES)
