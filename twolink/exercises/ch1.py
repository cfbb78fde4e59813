"""Exercises of Chapter 1 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

from dataclasses import replace as _replace

import numpy as np

from . import Exercise, register


def _ch1_gravity():
    from ..dynamics import gravity

    return gravity(np.radians([45.0, 0.0]))


def _ch1_friction_loss():
    from ..dynamics import energy
    from ..sim import simulate

    res = simulate((0.0, 0.0), 5.0)
    T, V = energy(res.q, res.qd)
    return float((T[0] + V[0]) - (T[-1] + V[-1]))


def _ch1_mismatch_torque():
    from ..dynamics import gravity
    from ..params import RobotParams

    p = RobotParams()
    return gravity([0.0, 0.0], _replace(p, L1=1.005)) - gravity([0.0, 0.0], p)


register(
    Exercise(
        "1.1",
        "gravity torques at q = (45, 0) deg",
        _ch1_gravity,
        atol=1e-3,
        hint="Use G1 = g (m1 rc1 + m2 L1) cos q1 + g m2 rc2 cos(q1 + q2), G2 = g m2 rc2 cos(q1 + q2), in N m.",
        wrong=lambda: np.array([22.54, 2.94]),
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
        wrong=lambda: np.array([0.098, 0.0]),
    )
)
