r"""Cubic polynomial trajectories (the course's ``TrajGen`` / ``TrajVal``).

A segment from :math:`p_0` to :math:`p_f` over duration :math:`T` with end velocities
:math:`v_0, v_f` is

.. math::
   p(\tau) = a_0 + a_1 \tau + a_2 \tau^2 + a_3 \tau^3, \quad
   a_0 = p_0,\; a_1 = v_0,\;
   a_2 = \frac{3(p_f - p_0)}{T^2} - \frac{2 v_0 + v_f}{T},\;
   a_3 = \frac{-2(p_f - p_0)}{T^3} + \frac{v_0 + v_f}{T^2}

with :math:`\tau = t - t_0`. Positions can be joint angles or task-space points: any
number of coordinates (the last axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import finite_array
from .errors import ShapeError

__all__ = ["CubicTrajectory", "TRAJECTORY_A", "TRAJECTORY_B", "JOINT_TRAJECTORY"]


def _cubic(p0: np.ndarray, pf: np.ndarray, v0: np.ndarray, vf: np.ndarray, T: float) -> np.ndarray:
    """Coefficients ``a0..a3`` (rows) of a cubic segment over ``T`` s (> 0); columns are coordinates.

    Examples
    --------
    >>> _cubic(np.array([0.0]), np.array([1.0]), np.array([0.0]), np.array([0.0]), 1.0)
    array([[ 0.],
           [ 0.],
           [ 3.],
           [-2.]])
    """
    d = pf - p0
    return np.stack([p0, v0, 3 * d / T**2 - (2 * v0 + vf) / T, -2 * d / T**3 + (v0 + vf) / T**2])


@dataclass(frozen=True)
class CubicTrajectory:
    """Piecewise-cubic trajectory through knots, continuous in position and velocity.

    Parameters
    ----------
    times : array_like, shape (n,)
        Strictly increasing knot times (s), ``n >= 2``.
    positions : array_like, shape (n, d)
        Knot positions (rad for joints, m for task space).
    velocities : array_like, shape (n, d), optional
        Knot velocities. Default: zero at both ends and, at each via point, the average of
        the adjacent segments' mean slopes, or zero where they change sign (Craig's heuristic).

    Examples
    --------
    Rest-to-rest in joint space, the report's Task 2 reference (degrees for readability):

    >>> traj = CubicTrajectory.rest_to_rest([30.0, 75.0], [-15.0, 45.0], 5.0)
    >>> pos, vel, acc = traj.evaluate([0.0, 2.5, 5.0])
    >>> pos.round(3)
    array([[ 30. ,  75. ],
           [  7.5,  60. ],
           [-15. ,  45. ]])
    >>> vel[1].round(3)  # the peak speed, 1.5 (qf - q0) / T, at mid-time
    array([-13.5,  -9. ])
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = finite_array(self.times, "times").ravel()
        pos = finite_array(self.positions, "positions")
        if pos.ndim == 1:
            pos = pos[:, None]
        if t.size < 2 or pos.shape[0] != t.size or pos.ndim != 2:
            raise ShapeError(f"need n >= 2 knot times and positions of shape (n, d); got times {t.shape}, positions {pos.shape}")
        if np.any(np.diff(t) <= 0):
            raise ShapeError(f"knot times must be strictly increasing, got {t}")
        if self.velocities is None:
            vel = np.zeros_like(pos)
            slopes = np.diff(pos, axis=0) / np.diff(t)[:, None]
            a, b = slopes[:-1], slopes[1:]  # the two segments' slopes at each via point
            vel[1:-1] = np.where(np.sign(a) == np.sign(b), 0.5 * (a + b), 0.0)
        else:
            vel = finite_array(self.velocities, "velocities").reshape(pos.shape)
        for name, val in (("times", t), ("positions", pos), ("velocities", vel)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)
        # the knots are checked above (finite, times increasing): the coefficients need no second check
        coeffs = np.stack([_cubic(pos[i], pos[i + 1], vel[i], vel[i + 1], t[i + 1] - t[i]) for i in range(t.size - 1)])
        coeffs.setflags(write=False)
        object.__setattr__(self, "_coeffs", coeffs)

    @classmethod
    def rest_to_rest(cls, start, goal, duration: float, t0: float = 0.0) -> "CubicTrajectory":
        """One segment from ``start`` to ``goal`` with zero end velocities."""
        return cls(np.array([t0, t0 + duration]), np.array([start, goal], dtype=float))

    @property
    def t_start(self) -> float:
        return float(self.times[0])

    @property
    def t_end(self) -> float:
        return float(self.times[-1])

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t``; each of shape ``t.shape + (d,)``.

        Outside ``[t_start, t_end]`` the trajectory rests at its end points.
        """
        t = finite_array(t, "t")
        tc = np.minimum(np.maximum(t, self.times[0]), self.times[-1])  # np.clip's numbers, without its wrapper's cost
        seg = np.minimum(np.maximum(np.searchsorted(self.times, tc, side="right") - 1, 0), self.times.size - 2)
        tau = (tc - self.times[seg])[..., None]
        a = self._coeffs[seg]  # (..., 4, d)
        pos = a[..., 0, :] + tau * (a[..., 1, :] + tau * (a[..., 2, :] + tau * a[..., 3, :]))
        vel = a[..., 1, :] + tau * (2 * a[..., 2, :] + 3 * tau * a[..., 3, :])
        acc = 2 * a[..., 2, :] + 6 * tau * a[..., 3, :]
        outside = ((t < self.times[0]) | (t > self.times[-1]))[..., None]
        return pos, np.where(outside, 0.0, vel), np.where(outside, 0.0, acc)

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at ``t`` (the reference interface of :func:`twolink.sim.simulate`)."""
        pos, vel, _ = self.evaluate(t)
        return pos, vel


#: The report's task-space trajectory A: (x, y) from (0.71, 1.08) m to (1.485, 0.041) m in 5 s, rest to rest.
TRAJECTORY_A = CubicTrajectory.rest_to_rest([0.71, 1.08], [1.485, 0.041], 5.0)
#: The report's trajectory B: from (0.71, 1.48) m to (1.39, -0.59) m in 5 s; it leaves the reachable workspace.
TRAJECTORY_B = CubicTrajectory.rest_to_rest([0.71, 1.48], [1.39, -0.59], 5.0)
#: The report's joint-space trajectory of Task 2: q from (30, 75) deg to (-15, 45) deg in 5 s.
JOINT_TRAJECTORY = CubicTrajectory.rest_to_rest(np.radians([30.0, 75.0]), np.radians([-15.0, 45.0]), 5.0)
