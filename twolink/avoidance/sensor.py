r"""The course's obstacle sensor ``sensor_t5`` and the map it gives (eq. 33).

Every robot period the sensor reports the distance ``d`` from the end-effector to the nearest
point of a hidden circle and the direction ``theta`` of that point (from +X0); beyond its range
both are 1000. Eq. 33 maps each reading to a point of the boundary:

.. math:: x_{obs} = x + d \cos\theta, \qquad y_{obs} = y + d \sin\theta
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import check_fields
from ..errors import ParameterError
from ..geometry import Circle

__all__ = ["Sensor", "ObstacleMap"]


class Sensor:
    """The course's ``sensor_t5`` around a known (to us, not to the robot) circle.

    Parameters
    ----------
    circle : Circle
    range : float
        Sensing range (m); beyond it :meth:`read` returns ``(1000, 1000)`` (:attr:`NO_READING`).
    noise : float
        Standard deviation (m) of Gaussian noise added to ``d`` (0: the course's exact sensor).
    seed : int, optional
        Seed of the noise.

    Examples
    --------
    >>> s = Sensor(Circle(1.0, 0.0, 0.1))
    >>> d, theta = s.read(1.0, 0.3)
    >>> round(d, 12), round(float(np.degrees(theta)), 9)
    (0.2, -90.0)
    >>> s.read(1.0, 0.6)
    (1000.0, 1000.0)
    >>> Sensor.NO_READING
    1000.0
    """

    #: What the sensor returns for ``d`` and ``theta`` when the obstacle is out of range.
    NO_READING = 1000.0

    def __init__(self, circle: Circle, range: float = 0.35, noise: float = 0.0, seed: int | None = None):  # noqa: A002
        if not isinstance(circle, Circle):
            raise ParameterError(f"circle must be a twolink.geometry.Circle, got {type(circle).__name__}")
        self.circle, self.range, self.noise = circle, range, noise
        check_fields(self, ("range", "noise"), unit="m")
        self.range, self.noise = float(range), float(noise)
        self._seed, self._rng = seed, None  # the generator is made at the first noisy reading (the same stream)
        self._z: list = []  # standard normal draws not used yet, drawn in blocks (the same stream as one at a time)

    def __repr__(self) -> str:
        return f"Sensor({self.circle!r}, range={self.range:g}, noise={self.noise:g})"

    def read(self, x: float, y: float) -> tuple[float, float]:
        """``(d, theta)``: distance (m) from ``(x, y)`` to the nearest point of the circle and its direction (rad).

        Inside the circle the nearest boundary point lies away from the centre; at the centre
        itself ``theta`` is 0. Out of range: ``(1000.0, 1000.0)``.

        Parameters
        ----------
        x, y : float
            End-effector position (m).

        Examples
        --------
        >>> Sensor(Circle(0.0, 0.0, 0.1)).read(0.0, 0.0)
        (0.1, 0.0)
        """
        c = self.circle
        vx, vy = x - c.x, y - c.y
        rho = math.hypot(vx, vy)
        d = abs(rho - c.r)
        if self.noise > 0:
            if not self._z:
                if self._rng is None:
                    self._rng = np.random.default_rng(self._seed)
                self._z = self._rng.standard_normal(256).tolist()[::-1]
            d = abs(d + self.noise * self._z.pop())
        if d > self.range:
            return self.NO_READING, self.NO_READING
        if rho == 0.0:
            return d, 0.0
        theta = math.atan2(-vy, -vx) if rho > c.r else math.atan2(vy, vx)
        return d, theta


class ObstacleMap:
    """The points mapped so far (eq. 33), their reading directions, and where nothing was read.

    A reading ``(d, theta)`` at ``(x, y)`` adds the boundary point ``(x + d cos theta, y + d sin
    theta)`` and the unit normal ``(cos theta, sin theta)`` (the centre lies ahead along it). Every
    reading, also an empty one, says that no obstacle point lies closer to ``(x, y)`` than ``d``
    (or than the range); :attr:`free` keeps those discs, which bound the obstacle's size.

    Parameters
    ----------
    range : float
        The sensor's range (m): the radius of a free disc when nothing is read.

    Examples
    --------
    >>> m = ObstacleMap()
    >>> m.add(1.0, 0.3, 0.2, -np.pi / 2)
    >>> m.add(1.0, 0.9, 1000.0, 1000.0)  # nothing in range
    >>> m.points.round(6).tolist(), len(m.free)
    ([[1.0, 0.1]], 2)
    """

    def __init__(self, range: float = 0.35):  # noqa: A002
        self.range = float(range)
        self._pts, self._nrm = _Rows(2), _Rows(2)  # the mapped points and their reading directions
        self._free = _Rows(3)  # (x, y, radius of a disc known to hold no obstacle point)
        self._newest = None

    def __len__(self) -> int:
        return len(self._pts.rows)

    def add(self, x: float, y: float, d: float, theta: float) -> None:
        """Add one reading taken at the end-effector position ``(x, y)``.

        Parameters
        ----------
        x, y : float
            End-effector position (m).
        d, theta : float
            The reading (1000 when nothing is in range).
        """
        if d >= Sensor.NO_READING:
            self._free.rows.append((x, y, self.range))
            return
        self._free.rows.append((x, y, d))
        c, s = math.cos(theta), math.sin(theta)
        self._newest = (x + d * c, y + d * s, c, s)
        self._pts.rows.append(self._newest[:2])
        self._nrm.rows.append((c, s))

    def newest(self) -> tuple[float, float, float, float] | None:
        """The last mapped point and its reading direction ``(x, y, nx, ny)`` as plain floats, or None.

        Examples
        --------
        >>> m = ObstacleMap()
        >>> m.add(1.0, 0.3, 0.2, 0.0)
        >>> m.newest()
        (1.2, 0.3, 1.0, 0.0)
        """
        return self._newest

    @property
    def free(self) -> np.ndarray:
        """The free discs, one row ``(x, y, radius)`` per reading (m), a read-only view."""
        return self._free.array()

    @property
    def points(self) -> np.ndarray:
        """The mapped boundary points, shape (m, 2) (m), a read-only view."""
        return self._pts.array()

    @property
    def normals(self) -> np.ndarray:
        """The reading directions as unit vectors, shape (m, 2), a read-only view."""
        return self._nrm.array()


class _Rows:
    """Rows of ``width`` floats appended one at a time (a list), read as one array (filled when read)."""

    def __init__(self, width: int):
        self.rows: list = []
        self._buf = np.empty((64, width))
        self._ro = _read_only(self._buf)
        self._filled = 0

    def array(self) -> np.ndarray:
        """All the rows, shape (n, width), a read-only view (rows never change once added)."""
        n, done = len(self.rows), self._filled
        if done < n:
            if n > len(self._buf):
                buf = np.empty((max(2 * len(self._buf), n), self._buf.shape[1]))
                buf[:done] = self._buf[:done]
                self._buf, self._ro = buf, _read_only(buf)
            if n - done < 4:  # the usual case, one row since the last read: a row from a tuple is the cheapest copy
                for i in range(done, n):
                    self._buf[i] = self.rows[i]
            else:
                self._buf[done:n] = self.rows[done:n]
            self._filled = n
        return self._ro[:n]


def _read_only(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v
