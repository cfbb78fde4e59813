"""Task 5: avoiding an unknown circular obstacle (Chapter 5), as a small package.

* :mod:`~twolink.avoidance.sensor`: the course's sensor and the map of eq. 33;
* :mod:`~twolink.avoidance.estimate`: the obstacle estimate (fits accepted on enough arc);
* :mod:`~twolink.avoidance.failsafe`: the fail-safe layer around every strategy;
* :mod:`~twolink.avoidance.protocol`: what a strategy sees (``obs``) and may answer;
* :mod:`~twolink.avoidance.replan` and :mod:`~twolink.avoidance.reactive`: the two built-in strategies;
* :mod:`~twolink.avoidance.runner`: one run, with the options grouped in a :class:`Protocol`;
* :mod:`~twolink.avoidance.scenarios`: the cases and the seeded obstacle generator;
* :mod:`~twolink.avoidance.evaluation`: the seeded Monte Carlo and its summary;
* :mod:`~twolink.avoidance.plots`: the chapter's figures.

Examples
--------
>>> from twolink.avoidance import Circle, run_avoidance
>>> run_avoidance(Circle(1.41, 0.43, 0.15), strategy="reactive").outcome
'reached'
"""

from ..geometry import Circle
from .estimate import Estimate, EstimateOptions, Estimator
from .evaluation import FALSE_STOP_CLEARANCE, evaluate, summarize, within_runs
from .failsafe import FailsafeLayer, FailsafeOptions
from .plots import draw_dead_zone, draw_obstacle, plot_avoidance
from .protocol import NewReference, Nominal, Observation, Setup, Stop, StrategyError
from .reactive import Reactive, ReactiveOptions
from .replan import Detour, Replan, ReplanOptions, plan_detour
from .runner import BOOK_PROTOCOL, OUTCOMES, REPORT_PROTOCOL, AvoidanceResult, ControlOptions, Protocol, run_avoidance
from .scenarios import CASES, classify, nominal_clearance, random_obstacle
from .sensor import NO_READING, ObstacleMap, Sensor

__all__ = [
    "Circle",
    "Sensor",
    "ObstacleMap",
    "NO_READING",
    "Estimate",
    "EstimateOptions",
    "Estimator",
    "FailsafeOptions",
    "FailsafeLayer",
    "Observation",
    "Setup",
    "Stop",
    "NewReference",
    "Nominal",
    "StrategyError",
    "Replan",
    "ReplanOptions",
    "Detour",
    "plan_detour",
    "Reactive",
    "ReactiveOptions",
    "Protocol",
    "ControlOptions",
    "BOOK_PROTOCOL",
    "REPORT_PROTOCOL",
    "OUTCOMES",
    "AvoidanceResult",
    "run_avoidance",
    "CASES",
    "classify",
    "nominal_clearance",
    "random_obstacle",
    "evaluate",
    "summarize",
    "within_runs",
    "FALSE_STOP_CLEARANCE",
    "draw_obstacle",
    "draw_dead_zone",
    "plot_avoidance",
]
