"""twolink: the helper package of the two-link arm course-companion book.

One module per concept of the course: :mod:`~twolink.kinematics`, :mod:`~twolink.dynamics`,
:mod:`~twolink.symbolic`, :mod:`~twolink.trajectory`, :mod:`~twolink.control`,
:mod:`~twolink.sim`, :mod:`~twolink.plotting`, :mod:`~twolink.reference` (task-space paths to joint
references, Chapter 3).
"""

from .errors import ParameterError, ShapeError, SimulationDiverged, TwolinkError, UnreachableError
from .params import RobotParams

__all__ = ["RobotParams", "TwolinkError", "ParameterError", "ShapeError", "UnreachableError", "SimulationDiverged"]
__version__ = "0.1.0"
