"""Exercises with automatic checks.

Each exercise has an id (``"1.2"`` = chapter 1, exercise 2), a reference solution computed
with :mod:`twolink` and a tolerance. In a notebook the reader writes ``check("1.2", answer)``:
it prints whether the answer is right (with a hint if not) and returns ``True``/``False``.
The test suite runs every check against its solution (must pass) and a wrong answer (must fail).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import replace as _replace

import numpy as np

__all__ = ["Exercise", "EXERCISES", "register", "check", "solution"]


@dataclass(frozen=True)
class Exercise:
    """One exercise with its reference solution.

    Parameters
    ----------
    id : str
        ``"chapter.number"``, e.g. ``"1.2"``.
    title : str
        Short description shown in the verdict.
    solution : callable
        ``solution()`` returns the reference answer (computed with twolink).
    atol, rtol : float
        Tolerances for numeric answers (``numpy.allclose``); booleans and strings must match exactly.
    hint : str
        Shown when an answer is wrong.
    wrong : callable, optional
        A plausible wrong answer, used by the tests to show the check can fail.

    Examples
    --------
    >>> ex = Exercise("0.1", "one plus one", lambda: 2.0)
    >>> ex.solution()
    2.0
    """

    id: str
    title: str
    solution: Callable[[], object]
    atol: float = 0.0
    rtol: float = 1e-3
    hint: str = ""
    wrong: Callable[[], object] | None = None  # a plausible wrong answer, used by the tests


EXERCISES: dict[str, Exercise] = {}


def register(ex: Exercise) -> Exercise:
    """Add ``ex`` to :data:`EXERCISES` (ids are unique).

    Parameters
    ----------
    ex : Exercise

    Examples
    --------
    >>> "1.1" in EXERCISES
    True
    """
    if ex.id in EXERCISES:
        raise ValueError(f"exercise {ex.id} is already registered")
    EXERCISES[ex.id] = ex
    return ex


def solution(ex_id: str):
    """The reference answer of exercise ``ex_id``.

    Parameters
    ----------
    ex_id : str

    Examples
    --------
    >>> solution("1.3")
    array([0.049, 0.   ])
    """
    return _get(ex_id).solution()


def _get(ex_id: str) -> Exercise:
    try:
        return EXERCISES[ex_id]
    except KeyError:
        raise ValueError(f"no exercise {ex_id!r}; known: {sorted(EXERCISES)}") from None


def check(ex_id: str, answer, *, quiet: bool = False) -> bool:
    """Check ``answer`` to exercise ``ex_id``; prints a verdict and returns whether it is right.

    Parameters
    ----------
    ex_id : str
        The exercise, e.g. ``"1.2"``.
    answer : object
        The reader's answer (number, array, bool or str as the exercise asks).
    quiet : bool
        Do not print the verdict.

    Examples
    --------
    >>> check("1.1", solution("1.1"))
    Exercise 1.1 (gravity torques at q = (45, 0) deg): correct.
    True
    >>> check("1.1", [0.0, 0.0], quiet=True)
    False
    """
    ex = _get(ex_id)
    ref = ex.solution()
    try:
        if isinstance(ref, (bool, str, np.bool_)):
            ok = answer == ref
        else:
            a = np.asarray(answer, dtype=float)
            ok = (
                a.shape == np.shape(ref)
                and bool(np.all(np.isfinite(a)))
                and bool(np.allclose(a, ref, atol=ex.atol, rtol=ex.rtol))
            )
    except (TypeError, ValueError):
        ok = False
    if not quiet:
        verdict = "correct." if ok else f"not yet. {ex.hint}".rstrip()
        print(f"Exercise {ex.id} ({ex.title}): {verdict}")
    return ok


# ---------------------------------------------------------------- Chapter 1
def _ch1_gravity():
    from .dynamics import gravity

    return gravity(np.radians([45.0, 0.0]))


def _ch1_friction_loss():
    from .dynamics import energy
    from .sim import simulate

    res = simulate((0.0, 0.0), 5.0)
    T, V = energy(res.q, res.qd)
    return float((T[0] + V[0]) - (T[-1] + V[-1]))


def _ch1_mismatch_torque():
    from .dynamics import gravity
    from .params import RobotParams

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


# ---------------------------------------------------------------- Chapter 4
def _ch4_task_velocity():
    from .taskspace import REPORT_TASK_GAINS_MODEL_FREE, TaskSpacePI

    pi = TaskSpacePI(REPORT_TASK_GAINS_MODEL_FREE, period=0.01)
    pi.integral = np.array([0.002, -0.001])
    return pi.command(p=(0.99, 0.52), p_ref=(1.00, 0.50), v_ref=(0.10, -0.20))


def _ch4_damping_threshold():
    from scipy.optimize import brentq

    from .kinematics import jacobian
    from .taskspace import DEFAULT_DAMPING, singular_values

    def smin(deg):
        return singular_values(jacobian([0.0, np.radians(deg)]))[1] - DEFAULT_DAMPING.epsilon

    return float(brentq(smin, 1e-3, 90.0, xtol=1e-10))


def _ch4_reach_limit():
    from .params import RobotParams

    p = RobotParams()
    return float(np.hypot(1.75, 0.40) - (p.L1 + p.L2))


def _ch4_design():
    from .control import REPORT_GAINS_MODEL_FREE, JointPID
    from .taskspace import REPORT_TASK_GAINS_MODEL_FREE, TaskPIGains, run_task_space
    from .trajectory import TRAJECTORY_A

    inner = JointPID(REPORT_GAINS_MODEL_FREE, gravity_compensation=False)
    Kp, Ki = 100.0, 5.0
    rms = run_task_space(TRAJECTORY_A, inner, TaskPIGains(Kp=(Kp, 0.5 * Kp), Ki=(Ki, 0.5 * Ki))).metrics().rms_error
    report = run_task_space(TRAJECTORY_A, inner, REPORT_TASK_GAINS_MODEL_FREE).metrics().rms_error
    return bool(Kp <= 100.0 and rms <= 2 / 3 * report)


register(
    Exercise(
        "4.1",
        "task velocity commanded by eq. 29, in m/s",
        _ch4_task_velocity,
        atol=1e-6,
        rtol=0.0,
        hint="e = p_ref - p; add e T to the running sum *first*, then v_C = v_ref + K_P e + K_I (sum), per axis.",
        wrong=lambda: np.array([0.602, -0.7005]),  # the integral before adding this instant's e T
    )
)
register(
    Exercise(
        "4.2",
        "elbow angle where sigma_min of J reaches epsilon = 0.05 m/rad, in deg",
        _ch4_damping_threshold,
        atol=0.05,
        rtol=0.0,
        hint="Solve sigma_min(J(0, q2)) = epsilon for q2 in (0, 90) deg, e.g. with scipy.optimize.brentq.",
        wrong=lambda: float(np.degrees(np.arcsin(0.05 / 0.6))),  # |det J| = epsilon, forgetting sigma_max
    )
)
register(
    Exercise(
        "4.4",
        "smallest possible final task error for a target at (1.75, 0.40) m, in m",
        _ch4_reach_limit,
        atol=1e-3,
        rtol=0.0,
        hint="The nearest reachable point lies on the circle r = L1 + L2 in the target's direction.",
        wrong=lambda: 1.75 - 1.6,  # the x distance only
    )
)
register(
    Exercise(
        "4.3",
        "task gains with K_Px <= 100/s and at most 2/3 of the report's RMS error, model-free inner loop",
        _ch4_design,
        hint="Your gains do not meet the specification yet: the RMS error falls roughly like 1/K_P (see the map of Section 5).",
        wrong=lambda: False,
    )
)


# ---------------------------------------------------------------- Chapter 3
def _ch3_reachable():
    from .kinematics import reachable

    return bool(reachable(0.2, 1.3))


def _ch3_branch():
    from .kinematics import fk, ik

    q = np.radians([-20.0, -50.0])
    return next(b for b in ("down", "up") if np.allclose(ik(*fk(q), elbow=b), q))


def _ch3_dead_zone_wide():
    from .kinematics import workspace_boundary
    from .params import RobotParams

    wide = _replace(RobotParams(), q2_limits=(-np.radians(120.0), np.radians(120.0)))
    return float(np.hypot(*workspace_boundary(wide).T).min())


def _ch3_time_out_of_reach():
    from .reference import JointReference
    from .trajectory import TRAJECTORY_B

    ref = JointReference(TRAJECTORY_B)
    t0, tf = ref.trajectory.t_start, ref.trajectory.t_end
    out, left = 0.0, t0 if not bool(ref.valid(t0)) else None  # `left`: when the target last went out of reach
    for tc, d in ref.crossings:
        if d > 0:  # entering
            out, left = out + (tc - left), None
        else:
            left = tc
    if left is not None:
        out += tf - left
    return float(out)


def _ch3_stable_factor():
    from scipy.optimize import brentq

    from .control import REPORT_GAINS_WITH_G, PIDGains, hold_spectral_radius

    q2 = np.radians(np.linspace(0.0, 90.0, 901))
    kp = np.asarray(REPORT_GAINS_WITH_G.Kp, dtype=float)

    def worst(s):
        return float(hold_spectral_radius(q2, PIDGains(Kp=tuple(s * kp)), hold=0.01).max()) - 1.0

    return float(brentq(worst, 0.05, 5.0, xtol=1e-10))


register(
    Exercise(
        "3.1",
        "is (0.2, 1.3) m reachable under the joint limits?",
        _ch3_reachable,
        hint="A polar angle beyond 60 deg is not the end: the bent elbow lets link 2 reach past the q1 = 60 deg ray. Answer True or False.",
        wrong=lambda: False,
    )
)
register(
    Exercise(
        "3.2",
        'IK branch of the pose q = (-20, -50) deg, "down" or "up"',
        _ch3_branch,
        hint='The "down" branch is q2 = +arccos D >= 0, the "up" branch q2 = -arccos D <= 0. Answer "down" or "up".',
        wrong=lambda: "down",
    )
)
register(
    Exercise(
        "3.3",
        "closest approach to the base with |q2| <= 120 deg, in m",
        _ch3_dead_zone_wide,
        atol=1e-3,
        rtol=0.0,
        hint="The end-effector is nearest the base at the largest |q2|: r = sqrt(L1^2 + L2^2 + 2 L1 L2 cos q2).",
        wrong=lambda: 1.166,  # sqrt(L1^2 + L2^2): the dead zone of the course's 90 deg limit
    )
)
register(
    Exercise(
        "3.4",
        "total time trajectory B's target is out of reach of the elbow-down branch, in s",
        _ch3_time_out_of_reach,
        atol=0.01,
        rtol=0.0,
        hint="Add up every interval where the target is not valid: the start outside the q1 = 60 deg edge and the dip into the dead zone.",
        wrong=lambda: 0.51,  # only the start, forgetting the dead zone
    )
)
register(
    Exercise(
        "3.5",
        "largest factor s with K_P = s (200, 37.5) stable for all 0 <= q2 <= 90 deg (10 ms hold)",
        _ch3_stable_factor,
        atol=2e-3,
        rtol=0.0,
        hint="Stable means T lambda < 2 for every eigenvalue lambda of A(q)^-1 K_P; the worst pose is the stretched arm.",
        wrong=lambda: 0.5 * _ch3_stable_factor(),  # T lambda < 1 instead of 2
    )
)


# ---------------------------------------------------------------- Chapter 2
import functools  # noqa: E402  (the block is appended; the solution of 2.3 is cached)


def _ch2_ku2_locked():
    from .control import effective_inertia, predicted_ultimate
    from .params import RobotParams

    p = RobotParams()
    return float(predicted_ultimate(effective_inertia((0.0, 0.0), 2, "locked", p), 0.01, friction=p.friction)[0])


def _ch2_deadbeat():
    from .control import effective_inertia
    from .params import RobotParams

    p, T = RobotParams(), 0.01
    J = float(effective_inertia((0.0, 0.0), 1, "free", p))
    if p.friction == 0.0:
        return J / T
    a = float(np.exp(-p.friction * T / J))  # z = a - (Kp/b)(1 - a) = 0
    return p.friction * a / (1.0 - a)


def _ch2_deadbeat_locked():
    from .control import effective_inertia

    return float(effective_inertia((0.0, 0.0), 1, "locked")) / 0.01


def _ch2_model_free_error(omega: float) -> float:
    from .batch import joint_tracking_metrics
    from .control import JointPID, pd_position_gains
    from .dynamics import mass_matrix
    from .errors import SimulationDiverged
    from .sim import simulate
    from .trajectory import JOINT_TRAJECTORY

    A = mass_matrix(JOINT_TRAJECTORY(np.array([2.5]))[0][0])
    gains = pd_position_gains((A[0, 0], A[1, 1]), omega=omega)
    try:
        res = simulate(
            JOINT_TRAJECTORY(np.array([0.0]))[0][0],
            5.0,
            controller=JointPID(gains, gravity_compensation=False),
            reference=JOINT_TRAJECTORY,
        )
    except SimulationDiverged:
        return float("inf")
    return float(joint_tracking_metrics(res)["max_error_deg"].max())


@functools.lru_cache(maxsize=1)
def _ch2_smallest_omega() -> float:
    grid = np.arange(5.0, 60.01, 1.0)
    ok = [_ch2_model_free_error(w) < 1.0 for w in grid]
    if not any(ok):
        return float("nan")
    i = ok.index(True)
    if i == 0:
        return float(grid[0])
    lo, hi = float(grid[i - 1]), float(grid[i])
    for _ in range(30):  # bisection on "max error < 1 deg"
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _ch2_model_free_error(mid) < 1.0 else (mid, hi)
    return hi


def _ch2_pose_band():
    from scipy.optimize import brentq

    from .control import effective_inertia, predicted_ultimate
    from .params import RobotParams

    p = RobotParams()

    def ku(deg):
        J = float(effective_inertia((0.0, np.radians(deg)), 1, "free", p))
        return predicted_ultimate(J, 0.01, friction=p.friction)[0]

    f = lambda deg: ku(deg) - 0.95 * ku(90.0)  # noqa: E731
    return 0.0 if f(0.0) >= 0 else float(brentq(f, 0.0, 90.0, xtol=1e-10))


register(
    Exercise(
        "2.1",
        "Ku2 with joint 1 locked at q = (0, 0), 10 ms hold, in N m s/rad",
        _ch2_ku2_locked,
        rtol=0.02,
        hint="Use Ku = 2 J / T with J the inertia joint 2's torque sees when joint 1 cannot move: the entry a22 of A(q).",
        wrong=lambda: 0.5 * _ch2_ku2_locked(),  # J/T: the deadbeat gain, not the ultimate one
    )
)
register(
    Exercise(
        "2.2",
        "deadbeat gain Kp1 (joint 2 free, q = (0, 0), 10 ms hold), in N m s/rad",
        _ch2_deadbeat,
        rtol=0.01,
        hint="Deadbeat means z = 1 - Kp T / J = 0; with joint 2 free J is the Schur complement a11 - a12^2 / a22.",
        wrong=_ch2_deadbeat_locked,  # a11 / T: joint 2 treated as locked
    )
)
register(
    Exercise(
        "2.3",
        "smallest omega_n (zeta = 1) with a model-free max joint error below 1 deg, in rad/s",
        _ch2_smallest_omega,
        atol=0.25,
        rtol=0.0,
        hint="The sag scales like G / Ki = G / (omega_n^2 J): raise omega_n until the model-free run stays within 1 deg.",
        wrong=lambda: 20.0,  # the sound tuning of Section 3: about 1.2 deg model-free
    )
)
register(
    Exercise(
        "2.4",
        "smallest elbow angle q2 in [0, 90] deg where Ku1 (joint 2 free) is within 5 % of its maximum",
        _ch2_pose_band,
        atol=0.1,
        rtol=0.0,
        hint="Ku1 = 2 J1(q2) / T with J1 = a11 - a12^2 / a22; it is largest at q2 = 90 deg. Solve Ku1(q2) = 0.95 Ku1(90 deg).",
        wrong=lambda: float(np.degrees(np.arccos(np.sqrt(0.95)))),  # 5 % of cos^2 q2 instead of 5 % of Ku
    )
)


# ---------------------------------------------------------------- Chapter 5
def _ch5_via_point():
    from .geometry import Circle, via_point

    return via_point((-2.0, 0.0), (2.0, 0.0), Circle(0.0, 0.0, 1.0), 0.0, "left")


def _ch5_classify():
    from .geometry import Circle
    from .obstacle import classify

    return classify(Circle(1.20, 0.30, 0.08))


def _ch5_kasa_span():
    from .geometry import fit_bias_study

    grid = np.arange(30.0, 181.0, 15.0)
    kasa = np.nanmedian(fit_bias_study(grid, ["kasa"], trials=100, seed=0)["kasa"], axis=1) / 0.15
    return float(grid[np.argmax(np.abs(kasa - 1.0) < 0.1)])


def _ch5_reactive_without_link_barriers():
    from collections import Counter

    from .obstacle import Sensor, run_avoidance

    reasons = Counter()
    for seed in range(50):  # the blocking rows of evaluate(50, strategies=["reactive"], link_cbf=False), run only
        s = Sensor.random(seed)
        if s.case == "blocking":
            r = run_avoidance(s.circle, strategy="reactive", seed=seed, noise=0.001, link_cbf=False)
            if r.outcome == "stopped":
                reasons[r.stop_reason] += 1
    return reasons.most_common(1)[0][0]


register(
    Exercise(
        "5.1",
        "via point on the left of B = (-2, 0) -> C = (2, 0) around the unit circle at the origin, in m",
        _ch5_via_point,
        atol=1e-3,
        rtol=0.0,
        hint="D is where the two tangents meet, not the tangent point: by symmetry on the y axis, at 2 tan 30 deg.",
        wrong=lambda: np.array([0.0, 1.0]),  # the top of the circle
    )
)
register(
    Exercise(
        "5.2",
        "case of the obstacle Circle(1.20, 0.30, 0.08) for trajectory A",
        _ch5_classify,
        hint='Compare its inner edge sqrt(1.2^2 + 0.3^2) - 0.08 with the dead-zone radius. Answer "clear", "avoidable" or "blocking".',
        wrong=lambda: "avoidable",
    )
)
register(
    Exercise(
        "5.3",
        "first arc span (30, 45, ..., 180 deg) where the median Kasa radius is within 10 % of the truth, in deg",
        _ch5_kasa_span,
        atol=0.5,
        rtol=0.0,
        hint="Run fit_bias_study(np.arange(30.0, 181.0, 15.0), ['kasa'], trials=100, seed=0) and compare the median / 0.15 with 1.",
        wrong=lambda: 30.0,
    )
)
register(
    Exercise(
        "5.4",
        "stop reason of most stopped blocking runs, reactive strategy without link barriers, seeds 0-49",
        _ch5_reactive_without_link_barriers,
        hint="Count r['stop_reason'] over the rows of evaluate(50, strategies=['reactive'], link_cbf=False) whose case is blocking.",
        wrong=lambda: "d < 5 mm + braking distance",  # the end-effector's fail-safe
    )
)
