"""Exercises of Chapter 1 (registered on import of :mod:`twolink.exercises`).

Numeric ones (1.1-1.3) are computed for the current :class:`~twolink.RobotParams` defaults, so
they follow an instructor's arm. Code ones (1.4-1.6) check the reader's function against the
package on random arms and poses.
"""

from __future__ import annotations

from dataclasses import replace as _replace

import numpy as np

from ._base import Exercise, register


def _ch1_gravity():
    from ..dynamics import gravity
    from ..params import RobotParams

    return gravity(np.radians([45.0, 0.0]), RobotParams())


def _ch1_friction_loss():
    from ..dynamics import energy
    from ..params import RobotParams
    from ..sim import simulate

    p = RobotParams()
    res = simulate((0.0, 0.0), 5.0, params=p)
    T, V = energy(res.q, res.qd, p)
    return float((T[0] + V[0]) - (T[-1] + V[-1]))


def _ch1_mismatch_torque():
    from ..dynamics import gravity
    from ..params import RobotParams

    p = RobotParams()
    return gravity([0.0, 0.0], _replace(p, L1=1.005 * p.L1)) - gravity([0.0, 0.0], p)


def _random_arm(rng):
    """A random physical arm (lengths, masses, COM offsets, inertias, g, friction) for the code exercises."""
    from ..params import RobotParams

    L1, L2 = rng.uniform(0.3, 2.0, 2)
    return RobotParams(
        L1=L1,
        L2=L2,
        m1=rng.uniform(0.2, 5),
        m2=rng.uniform(0.2, 5),
        rc1=rng.uniform(0.05, 1.0) * L1,
        rc2=rng.uniform(0.05, 1.0) * L2,
        I1=rng.uniform(0.01, 1),
        I2=rng.uniform(0.01, 1),
        g=rng.uniform(1, 20),
        friction=rng.uniform(0, 0.5),
    )


def _pose_and_arm(rng):
    return rng.uniform(-np.pi, np.pi, 2), _random_arm(rng)


def _ref_inertia():
    from ..dynamics import mass_matrix

    return mass_matrix


def _wrong_inertia():
    from ..dynamics import mass_matrix

    return lambda q, p: mass_matrix(q, _replace(p, I1=0.0, I2=0.0))  # the J_w^T I J_w terms left out


def _ref_centrifugal():
    from ..symbolic import lambdify_dynamics

    return lambdify_dynamics()["C"]


def _wrong_centrifugal():
    from ..dynamics import mass_matrix

    def no_third_term(q, p, eps=1e-6):  # b_{i,jk} = (a_ijk + a_ikj) / 2: the - a_jki term forgotten
        dA = [(mass_matrix(q + e, p) - mass_matrix(q - e, p)) / (2 * eps) for e in np.eye(2) * eps]
        b = lambda i, j, k: 0.5 * (dA[k][i, j] + dA[j][i, k])  # noqa: E731
        return np.array([[b(0, 0, 0), b(0, 1, 1)], [b(1, 0, 0), b(1, 1, 1)]])

    return no_third_term


def _ref_gravity():
    from ..dynamics import gravity

    return gravity


def _wrong_gravity():
    def no_elbow_term(q, p):  # link 2's weight acting at the elbow (the m2 L1 term) left out
        g2 = p.g * p.m2 * p.rc2 * np.cos(q[0] + q[1])
        return np.array([p.g * p.m1 * p.rc1 * np.cos(q[0]) + g2, g2])

    return no_elbow_term


register(
    Exercise(
        "1.1",
        "gravity torques at q = (45, 0) deg",
        _ch1_gravity,
        atol=1e-3,
        hint="Use G1 = g (m1 rc1 + m2 L1) cos q1 + g m2 rc2 cos(q1 + q2), G2 = g m2 rc2 cos(q1 + q2), in N m.",
        wrong=lambda: np.cos(np.radians(45.0)) * _ch1_gravity()[1] * np.array([1.0, 1.0]),
    )
)
register(
    Exercise(
        "1.2",
        "energy dissipated by friction in the 5 s free fall",
        _ch1_friction_loss,
        rtol=1e-3,
        hint="Simulate zero torque from rest at (0, 0) and compare T + V at the start and the end (J).",
        wrong=lambda: 0.0,
    )
)
register(
    Exercise(
        "1.3",
        "torque error of the gravity model when L1 is 0.5 % longer, at q = (0, 0)",
        _ch1_mismatch_torque,
        atol=1e-6,
        hint="G of the plant minus G of the model, in N m; only the m2 L1 term changes.",
        wrong=lambda: 2.0 * _ch1_mismatch_torque(),
    )
)
register(
    Exercise(
        "1.4",
        "the inertia matrix A(q) from the centre-of-mass Jacobians",
        _ref_inertia,
        atol=1e-9,
        rtol=1e-9,
        hint="A = m1 Jv1^T Jv1 + I1 Jw1^T Jw1 + m2 Jv2^T Jv2 + I2 Jw2^T Jw2; in the plane Jw1 = [1, 0], Jw2 = [1, 1].",
        wrong=_wrong_inertia,
        cases=_pose_and_arm,
        signature="inertia_matrix(q, p) -> 2x2 array (kg m^2)",
    )
)
register(
    Exercise(
        "1.5",
        "the centrifugal matrix C(q) from the Christoffel symbols of A(q)",
        _ref_centrifugal,
        atol=1e-6,
        rtol=1e-6,
        hint="b_{i,jk} = (a_ijk + a_ikj - a_jki) / 2 with a_ijk = d a_ij / d q_k; C = [[b_1,11, b_1,22], [b_2,11, b_2,22]].",
        wrong=_wrong_centrifugal,
        cases=_pose_and_arm,
        signature="centrifugal_matrix(q, p) -> 2x2 array (kg m^2)",
    )
)
register(
    Exercise(
        "1.6",
        "the gravity vector G(q) as the gradient of the potential energy",
        _ref_gravity,
        atol=1e-6,
        rtol=1e-6,
        hint="V = g (m1 y_c1 + m2 y_c2) with y_c1 = rc1 sin q1, y_c2 = L1 sin q1 + rc2 sin(q1 + q2); G = dV/dq.",
        wrong=_wrong_gravity,
        cases=_pose_and_arm,
        signature="gravity_torques(q, p) -> array of 2 (N m)",
    )
)
