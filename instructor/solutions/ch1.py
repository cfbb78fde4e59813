"""Chapter 1: solutions and wrong answers."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from twolink import RobotParams, dynamics
from twolink.sim import simulate


def gravity_45():
    p = RobotParams()
    c1, c12 = np.cos(np.radians(45.0)), np.cos(np.radians(45.0 + 0.0))
    g2 = p.g * p.m2 * p.rc2 * c12
    return [p.g * (p.m1 * p.rc1 + p.m2 * p.L1) * c1 + g2, g2]


def gravity_45_in_degrees():
    p = RobotParams()
    g2 = p.g * p.m2 * p.rc2 * np.cos(45.0)
    return [p.g * (p.m1 * p.rc1 + p.m2 * p.L1) * np.cos(45.0) + g2, g2]


def energy_lost(friction=True):
    p = RobotParams() if friction else replace(RobotParams(), friction=0.0)
    run = simulate((0.0, 0.0), 5.0, params=p)
    T, V = dynamics.energy(run.q, run.qd, p)
    return (T[0] + V[0]) - (T[-1] + V[-1])


def leftover(sign=1.0):
    p = RobotParams()
    plant = replace(p, L1=1.005 * p.L1)
    return [sign * -p.g * p.m2 * (plant.L1 - p.L1) * np.cos(0.0), 0.0]


def inertia_matrix(q, p):
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    Jv1 = np.array([[-p.rc1 * s1, 0.0], [p.rc1 * c1, 0.0]])
    Jv2 = np.array([[-p.L1 * s1 - p.rc2 * s12, -p.rc2 * s12], [p.L1 * c1 + p.rc2 * c12, p.rc2 * c12]])
    Jw1, Jw2 = np.array([[1.0, 0.0]]), np.array([[1.0, 1.0]])
    return p.m1 * Jv1.T @ Jv1 + p.m2 * Jv2.T @ Jv2 + p.I1 * Jw1.T @ Jw1 + p.I2 * Jw2.T @ Jw2


def inertia_no_rotation(q, p):
    return inertia_matrix(q, replace(p, I1=0.0, I2=0.0))


def centrifugal_matrix(q, p, third_term=True):
    eps, q = 1e-6, np.asarray(q, dtype=float)
    dA = [(dynamics.mass_matrix(q + e, p) - dynamics.mass_matrix(q - e, p)) / (2 * eps) for e in np.eye(2) * eps]

    def b(i, j, k):
        return 0.5 * (dA[k][i, j] + dA[j][i, k] - (dA[i][j, k] if third_term else 0.0))

    return np.array([[b(0, 0, 0), b(0, 1, 1)], [b(1, 0, 0), b(1, 1, 1)]])


def gravity_torques(q, p, elbow=True):
    q = np.asarray(q, dtype=float)

    def potential(q):
        y_c1 = p.rc1 * np.sin(q[0])
        y_c2 = (p.L1 * np.sin(q[0]) if elbow else 0.0) + p.rc2 * np.sin(q[0] + q[1])
        return p.g * (p.m1 * y_c1 + p.m2 * y_c2)

    eps = 1e-6
    return np.array([(potential(q + e) - potential(q - e)) / (2 * eps) for e in np.eye(2) * eps])


SOLUTIONS = {
    "1.1": gravity_45,
    "1.2": energy_lost,
    "1.3": leftover,
    "1.4": lambda: inertia_matrix,
    "1.5": lambda: centrifugal_matrix,
    "1.6": lambda: gravity_torques,
}
WRONG = {
    "1.1": gravity_45_in_degrees,
    "1.2": lambda: energy_lost(friction=False),
    "1.3": lambda: leftover(-1.0),
    "1.4": lambda: inertia_no_rotation,
    "1.5": lambda: lambda q, p: centrifugal_matrix(q, p).T,
    "1.6": lambda: lambda q, p: gravity_torques(q, p, elbow=False),
}
