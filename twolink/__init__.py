"""twolink: the helper package of the two-link arm course-companion book.

Read it bottom up: the reading order is the import order. Each module imports only modules on a
lower floor, or earlier on its own floor (``tests/test_shape.py`` holds this), so any module can
be read knowing only what comes before it.

0. :mod:`~twolink.errors`, :mod:`~twolink.params` (:class:`RobotParams`), ``_validate`` (input
   checks), ``_core`` (the compiled kernels) and ``_pack`` (the course's objects as the kernels' flat arrays);
1. :mod:`~twolink.gains` (the controllers' settings and the joint controller's contract),
   :mod:`~twolink.kinematics`, :mod:`~twolink.dynamics`, :mod:`~twolink.trajectory`,
   :mod:`~twolink.symbolic`, ``_player`` (the players of the animations and
   precomputed sliders, and the palette PNGs);
2. :mod:`~twolink.conversion`, ``_circles`` (the span of points and the arm's clearance from a circle),
   :mod:`~twolink.geometry`, :mod:`~twolink.plotting`,
   :mod:`~twolink.stability` (the sampled loop's eigenvalues), :mod:`~twolink.sim` (the simulator);
3. :mod:`~twolink.control` (tuning), :mod:`~twolink.batch`, :mod:`~twolink.reference`,
   :mod:`~twolink.taskresult`;
4. :mod:`~twolink.taskspace` (the task-space loop and its gain sweep);
5. :mod:`~twolink.avoidance` (Chapter 5's subpackage);
6. :mod:`~twolink.widgets`, :mod:`~twolink.tables`, :mod:`~twolink.diagrams`, :mod:`~twolink.exercises`.

Each name has one home, the module that defines it: import it from there (this package itself
also offers :class:`RobotParams` and the errors, for short).
"""

from .errors import ParameterError, ShapeError, SimulationDiverged, TwolinkError, UnreachableError
from .params import RobotParams

__all__ = ["RobotParams", "TwolinkError", "ParameterError", "ShapeError", "UnreachableError", "SimulationDiverged"]
__version__ = "0.1.0"
