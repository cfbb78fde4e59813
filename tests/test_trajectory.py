from __future__ import annotations

import numpy as np
import pytest

from twolink.errors import ShapeError
from twolink.trajectory import JOINT_TRAJECTORY, TRAJECTORY_A, CubicTrajectory


def test_rest_to_rest_boundary_conditions():
    for traj in (TRAJECTORY_A, JOINT_TRAJECTORY):
        pos, vel, _ = traj.evaluate(np.array([0.0, 5.0]))
        np.testing.assert_allclose(pos, traj.positions, atol=1e-14)
        np.testing.assert_allclose(vel, 0.0, atol=1e-14)


def test_velocity_and_acceleration_are_derivatives(rng):
    traj = CubicTrajectory([0.0, 1.0, 2.5, 4.0], rng.normal(size=(4, 3)))
    t = np.linspace(0.01, 3.99, 200)
    h = 1e-6
    p_plus, v_plus, _ = traj.evaluate(t + h)
    p_minus, v_minus, _ = traj.evaluate(t - h)
    _, vel, acc = traj.evaluate(t)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * h), vel, atol=1e-6)
    kinks = np.isin(np.round(t, 2), [1.0, 2.5])  # acceleration jumps at via points
    np.testing.assert_allclose(((v_plus - v_minus) / (2 * h))[~kinks], acc[~kinks], atol=1e-5)


def test_via_points_continuous_and_passed(rng):
    knots = rng.normal(size=(5, 2))
    traj = CubicTrajectory(np.arange(5.0), knots)
    pos, _, _ = traj.evaluate(np.arange(5.0))
    np.testing.assert_allclose(pos, knots, atol=1e-13)
    left, vl, _ = traj.evaluate(np.arange(1, 4) - 1e-9)
    right, vr, _ = traj.evaluate(np.arange(1, 4) + 1e-9)
    np.testing.assert_allclose(left, right, atol=1e-7)
    np.testing.assert_allclose(vl, vr, atol=1e-6)


def test_rests_outside_its_interval():
    pos, vel, acc = TRAJECTORY_A.evaluate(np.array([-1.0, 6.0]))
    np.testing.assert_allclose(pos, TRAJECTORY_A.positions)
    assert np.all(vel == 0) and np.all(acc == 0)


def test_central_differences_match_the_analytic_velocity_inside():
    """Chapter 2's gradient reference (MATLAB's ``gradient``, the report's way) differs from the cubic's velocity only
    by O(dt^2) inside and at the one-sided ends."""
    t = np.arange(0, 5.001, 0.01)
    pos, vel, _ = JOINT_TRAJECTORY.evaluate(t)
    num = np.gradient(pos, 0.01, axis=0)
    np.testing.assert_allclose(num[1:-1], vel[1:-1], atol=1e-5)
    assert np.abs(num[0] - vel[0]).max() > 0  # one-sided at the ends, as MATLAB's gradient


@pytest.mark.parametrize(
    "times, pos", [([0.0, 0.0], [[0], [1]]), ([0.0], [[0]]), ([0, 1], [[0], [np.nan]]), ([0, 1, 2], [[0], [1]])]
)
def test_bad_knots(times, pos):
    with pytest.raises(ShapeError):
        CubicTrajectory(times, pos)
