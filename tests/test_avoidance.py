"""Chapter 5: the avoidance package (sensor, estimate, fail-safes, strategy contract, runner, generator, evaluation)."""

from __future__ import annotations

import ast
import inspect
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import twolink.avoidance as av
from twolink._circles import arm_clearance, dead_zone_radius
from twolink.avoidance import (
    BOOK_READING_RULES,
    BOOK_RULES,
    REPORT_RULES,
    AvoidanceResult,
    Circle,
    NewReference,
    Nominal,
    ObstacleMap,
    Sensor,
    Stop,
    Strategy,
    classify,
    evaluate,
    nominal_clearance,
    plan_detour,
    random_obstacle,
    run_avoidance,
    summarize,
)
from twolink.avoidance._shared import CASES
from twolink.avoidance.estimate import EstimateOptions, Estimator, _largest_consistent_disc
from twolink.errors import ContractError, ParameterError, StrategyError
from twolink.geometry import segment_distance
from twolink.params import RobotParams
from twolink.trajectory import TRAJECTORY_A, CubicTrajectory

from .arms import ARMS

FAR = Circle(5.0, 5.0, 0.1)

# ---------------------------------------------------------------------------------- sensor, map, estimate


def test_sensor_outside_inside_and_out_of_range():
    c = Circle(1.2, 0.4, 0.1)
    s = Sensor(c)
    # outside: distance to the nearest point and its direction; eq. 33 lands on the circle
    for P in [(1.2, 0.7), (1.45, 0.4), (1.0, 0.2), (1.3, 0.61)]:
        d, th = s.read(*P)
        rho = math.hypot(P[0] - c.x, P[1] - c.y)
        assert d == pytest.approx(rho - c.r, abs=1e-15)
        N = (P[0] + d * math.cos(th), P[1] + d * math.sin(th))
        assert math.hypot(N[0] - c.x, N[1] - c.y) == pytest.approx(c.r, abs=1e-12)
        # the nearest point lies on the segment from P to the centre
        assert segment_distance(N, P, c.center) == pytest.approx(0.0, abs=1e-12)
    # inside: the nearest boundary point is away from the centre
    d, th = s.read(1.25, 0.4)
    assert d == pytest.approx(0.05) and th == pytest.approx(0.0)
    # beyond range: both 1000
    assert s.read(1.2, 0.4 + 0.1 + 0.36) == (Sensor.NO_READING, Sensor.NO_READING)
    assert s.read(1.2, 0.4 + 0.1 + 0.34)[0] == pytest.approx(0.34)


def test_sensor_noise_is_seeded():
    c = Circle(1.2, 0.4, 0.1)
    a = [Sensor(c, noise=0.002, seed=5).read(1.2, 0.7) for _ in range(3)]
    b = [Sensor(c, noise=0.002, seed=5).read(1.2, 0.7) for _ in range(3)]
    assert a == b
    s = Sensor(c, noise=0.002, seed=1)
    ds = np.array([s.read(1.2, 0.7)[0] for _ in range(2000)])
    assert abs(ds.mean() - 0.2) < 3 * 0.002 / math.sqrt(2000) * 1.5
    assert ds.std() == pytest.approx(0.002, rel=0.1)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.0, 2 * math.pi),
    st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.0, 0.5)), min_size=0, max_size=8),
)
def test_largest_consistent_disc_is_tangent_and_overlaps_no_free_disc(angle, free):
    N, n = np.array([0.2, 0.1]), np.array([math.cos(angle), math.sin(angle)])
    # keep only free discs that do not already contain N (a reading never maps a point inside a free disc)
    free = [f for f in free if math.hypot(N[0] - f[0], N[1] - f[1]) >= f[2]]
    c = _largest_consistent_disc(N, n, free, 0.2)
    assert c.r <= 0.2 + 1e-12
    assert math.hypot(c.x - N[0], c.y - N[1]) == pytest.approx(c.r, abs=1e-9)  # tangent at N
    for x, y, b in free:
        assert math.hypot(c.x - x, c.y - y) >= c.r + b - 1e-9 or c.r <= 1e-4


def _feed(points_angles, circle, estimator, m, d_far=0.3):
    est = None
    for k, a in enumerate(points_angles):
        P = (circle.x + (circle.r + d_far) * math.cos(a), circle.y + (circle.r + d_far) * math.sin(a))
        d, th = Sensor(circle).read(*P)
        m.add(*P, d, th)
        est = estimator.update(4 * k, 0.04 * k, m, d)
    return est


def test_fit_is_accepted_only_on_enough_arc():
    c = Circle(1.3, 0.5, 0.15)
    short = _feed(np.linspace(2.0, 2.0 + math.radians(8), 30), c, Estimator(EstimateOptions()), ObstacleMap())
    assert short.fit is None and short.circle is not None  # the working estimate exists, the fit is not accepted
    long = _feed(np.linspace(2.0, 2.0 + math.radians(40), 30), c, Estimator(EstimateOptions()), ObstacleMap())
    assert long.fit is not None and long.fit.circle.r == pytest.approx(0.15, abs=1e-6)
    # the report's options accept the short arc (no arc check) once 50 points are in
    rep = _feed(np.linspace(2.0, 2.0 + math.radians(8), 60), c, Estimator(REPORT_RULES.estimate), ObstacleMap())
    assert rep.fit is not None and rep.fit.method == "kasa"


def test_options_reject_bad_values():
    for bad in (dict(min_points=1), dict(fit_tol=-1.0)):
        with pytest.raises(ParameterError):
            EstimateOptions(**bad)
    with pytest.raises(ParameterError, match="damping"):
        replace(BOOK_RULES.control, damping=0.0)
    with pytest.raises(ParameterError, match="rules must be a Rules"):
        run_avoidance(FAR, rules={"fit_method": "kasa"})
    with pytest.raises(ParameterError, match="hold"):
        replace(BOOK_RULES.control, hold=0.0)
    with pytest.raises(ParameterError, match="barrier_margin"):
        replace(BOOK_RULES.control, barrier_margin=-0.01)


# ------------------------------------------------------------------- the runner and the strategy contract


def test_run_starts_on_the_path_and_settles_without_a_time_cap():
    from twolink.taskspace import start_configuration

    res = run_avoidance(FAR)
    assert res.q[0] == pytest.approx(start_configuration(TRAJECTORY_A), abs=1e-12)
    assert res.t[-1] == pytest.approx(TRAJECTORY_A.t_end + BOOK_RULES.control.settle)
    assert res.outcome == "reached" and res.stop_reason is None and res.fit is None
    assert np.all(res.d == Sensor.NO_READING)
    err = np.hypot(res.x - 1.485, res.y - 0.041)
    assert err[res.t >= res.t_goal].max() < BOOK_RULES.control.goal_tol  # it stays at the goal to the end


def test_nominal_run_is_the_task_space_loop_of_chapter_4():
    """With nothing in range, the runner is eq. 29 + DLS + the joint loop: the same numbers as run_task_space."""
    from twolink.control import design_gains
    from twolink.gains import REPORT_TASK_GAINS_WITH_G, JointPID
    from twolink.taskspace import run_task_space

    res = run_avoidance(FAR, strategy=Nominal(), rules=BOOK_RULES)
    k = int(round(TRAJECTORY_A.t_end / 0.01))  # before the arrival hold
    ts = run_task_space(
        TRAJECTORY_A, JointPID(design_gains(RobotParams()), gravity_compensation=True), REPORT_TASK_GAINS_WITH_G, damping=1e-2
    )
    assert res.sim.q[: k * 10] == pytest.approx(ts.sim.q[: k * 10], abs=1e-12)


def test_result_fields():
    res = run_avoidance(Circle(1.4, 0.42, 0.12))
    n = res.t.size
    assert res.q.shape == (n, 2) and res.x.shape == res.y.shape == res.d.shape == (n,)
    assert res.outcome in AvoidanceResult.OUTCOMES
    assert res.min_clearance == pytest.approx(float(arm_clearance(res.sim.q, res.circle).min()))
    assert res.min_tip_distance == pytest.approx(float(res.circle.distance(res.sim.x, res.sim.y).min()))


class _Bad:
    def __init__(self, answer):
        self.answer = answer

    def command(self, obs):
        return self.answer


@pytest.mark.parametrize("answer", ["fast", None, (1.0, 2.0, 3.0), (math.nan, 0.0), {"vx": 1.0}])
def test_bad_strategy_answers_give_clear_errors(answer):
    with pytest.raises(StrategyError, match="command"):
        run_avoidance(FAR, strategy=_Bad(answer))


def test_bad_strategies_are_refused():
    with pytest.raises(StrategyError, match="replan"):
        run_avoidance(FAR, strategy="teleport")
    with pytest.raises(ContractError, match="command"):
        run_avoidance(FAR, strategy=object())
    with pytest.raises(ContractError):
        evaluate(1, strategies=[object()], workers=1)


@pytest.mark.parametrize("answer", [(math.inf, 0.0), (0.0, -math.inf), np.zeros(3), np.zeros((2, 2)), (1j, 0.0)])
def test_non_finite_or_misshapen_velocities_are_clear_errors_with_the_time(answer):
    with pytest.raises(StrategyError, match=r"(?s)strategy '_Bad'.*at t = 0 s") as info:
        run_avoidance(FAR, strategy=_Bad(answer))
    assert info.value.strategy == "_Bad" and info.value.time == 0.0


def _with_max_speed(v, rules=BOOK_RULES):
    return replace(rules, failsafe=replace(rules.failsafe, max_speed=v))


@pytest.mark.parametrize("rules", [BOOK_RULES, REPORT_RULES], ids=["book", "report"])
def test_a_huge_command_is_clamped_and_does_not_diverge(rules):
    res = run_avoidance(FAR, strategy=_Bad((1e6, 0.0)), rules=rules)  # the case
    assert res.outcome != "diverged" and np.isfinite(res.sim.q).all()
    assert res.clamped == res.t.size - 1  # every period the strategy was asked: it always asks for 1e6 m/s
    if rules is BOOK_RULES:  # until the arm is stretched out: about the bound (the joint loop overshoots a little)
        v = np.hypot(np.diff(res.x), np.diff(res.y)) / np.diff(res.t)
        assert v[:20].max() < 1.5 * rules.failsafe.max_speed
    # the clamp is what saves it: with the bound out of the way the same strategy diverges at once (about 10 ms)
    off = run_avoidance(FAR, strategy=_Bad((1e6, 0.0)), rules=_with_max_speed(1e12, rules))
    assert off.outcome == "diverged" and off.sim.t[-1] <= 0.02


def test_a_clamped_command_keeps_its_direction_and_the_bound_is_exact():
    layer = av.FailsafeLayer(av.FailsafeOptions(max_speed=2.0))
    assert layer.limit(0.3, -0.4) == (0.3, -0.4, False)
    assert layer.limit(2.0, 0.0) == (2.0, 0.0, False)  # at the bound: unchanged
    vx, vy, clamped = layer.limit(3.0, -4.0)
    assert clamped and (vx, vy) == pytest.approx((1.2, -1.6), rel=1e-15)
    vx, vy, clamped = layer.limit(1e308, 1e308)  # hypot overflows: scaled first
    assert clamped and (vx, vy) == pytest.approx((math.sqrt(2.0), math.sqrt(2.0)), rel=1e-15)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e300, 1e300), st.floats(-1e300, 1e300), st.floats(1e-3, 1e3))
def test_limit_never_exceeds_the_bound_and_never_changes_a_slower_command(vx, vy, m):
    ox, oy, clamped = av.FailsafeLayer(av.FailsafeOptions(max_speed=m)).limit(vx, vy)
    assert math.hypot(ox, oy) <= m * (1 + 1e-15)
    assert clamped == (math.hypot(vx, vy) > m)
    if not clamped:
        assert (ox, oy) == (vx, vy)
    else:  # the same direction
        assert ox * vy == pytest.approx(oy * vx, abs=1e-12 * m * max(abs(vx), abs(vy))) and ox * vx + oy * vy > 0


@pytest.mark.parametrize("v", [0.0, -1.0, math.nan, math.inf, True, "2"])
def test_max_speed_must_be_a_finite_speed(v):
    with pytest.raises(ParameterError, match="max_speed"):
        av.FailsafeOptions(max_speed=v)


def test_the_built_in_strategies_are_never_clamped():
    for seed in (0, 7, 13):
        circle, _ = random_obstacle(seed)
        for strategy in ("replan", "reactive", Nominal()):
            res = run_avoidance(circle, strategy=strategy, seed=seed, noise=0.001)
            assert res.clamped == 0, (seed, strategy)


def test_a_far_away_new_reference_is_clamped_and_a_non_finite_one_is_an_error():
    class Jump:
        def __init__(self, where):
            self.where = where

        def command(self, obs):
            if obs.k == 10:
                return NewReference(lambda t: (np.full((np.size(t), 2), self.where), np.zeros((np.size(t), 2))))
            return obs.v_nominal

    res = run_avoidance(FAR, strategy=Jump(1e300))  # eq. 29 toward it: a huge but finite command
    assert res.outcome != "diverged" and res.clamped > 0
    with pytest.raises(StrategyError, match=r"'Jump': the NewReference returned at t = 0.1 s"):
        run_avoidance(FAR, strategy=Jump(math.nan))
    with pytest.raises(StrategyError, match=r"'Jump'.*non-finite"):
        run_avoidance(
            FAR, strategy=Jump(1.7e308)
        )  # finite, but eq. 29 overflows (the reference's error times Kp, or its integral)


class _Boom:
    """A strategy with a bug that shows at t = 0.5 s."""

    name = "boom"

    def command(self, obs):
        if obs.t >= 0.5:
            return 1 / 0
        return obs.v_nominal


def test_an_exception_in_a_strategy_is_a_strategy_error_with_name_time_and_observation():
    with pytest.raises(StrategyError) as info:
        run_avoidance(FAR, strategy=_Boom())
    err = info.value
    assert isinstance(err.__cause__, ZeroDivisionError)
    msg = str(err)
    assert "'boom' (_Boom)" in msg and "ZeroDivisionError" in msg and "division by zero" in msg
    assert "at t = 0.5 s (period k = 50)" in msg and "q = (" in msg and "v_nominal = (" in msg and "d = None m" in msg
    assert err.strategy == "boom" and err.time == pytest.approx(0.5)
    assert isinstance(err, ParameterError)  # a twolink error: the 5.5 check (_score_strategy) and the notebooks catch it


def test_an_exception_in_reset_is_a_strategy_error_too():
    class BadReset(Nominal):
        def reset(self, setup):
            raise KeyError("state")

        def __repr__(self):
            return "BadReset(level=3)"

    with pytest.raises(StrategyError, match=r"'nominal' \(BadReset\) = BadReset\(level=3\) raised KeyError in reset") as info:
        run_avoidance(FAR, strategy=BadReset())
    assert isinstance(info.value.__cause__, KeyError)


def test_strategy_errors_survive_pickling_with_their_attributes():
    import pickle

    err = pickle.loads(pickle.dumps(StrategyError("boom at t = 0.5 s", "boom", 0.5)))
    assert (str(err), err.strategy, err.time) == ("boom at t = 0.5 s", "boom", 0.5)


@pytest.mark.parametrize("gamma", [0.0, -1.0, math.nan, math.inf, "fast"])
def test_a_bad_joint_barrier_is_refused(gamma):
    class Barrier(Nominal):
        joint_barrier = gamma

    with pytest.raises(StrategyError, match="joint_barrier"):
        run_avoidance(FAR, strategy=Barrier())


def test_a_misspelt_optional_member_is_refused_with_did_you_mean():
    class Barrier(Nominal):
        joint_barier = 4.0  # joint_barrier, misspelt: it would be silently ignored by a probe

    with pytest.raises(ContractError, match="'joint_barier': did you mean 'joint_barrier'"):
        run_avoidance(FAR, strategy=Barrier())

    class Resets(Nominal):
        def rest(self, setup): ...

    with pytest.raises(ContractError, match="did you mean 'reset'"):
        evaluate(1, strategies=(Resets(),), workers=1)  # refused up front, not in a worker


def test_a_strategy_without_command_is_refused_before_the_run():
    class Commander:
        name = "no command"

        def comand(self, obs):
            return obs.v_nominal

    for bad, what in ((object(), "lacks the required member"), (Commander(), "did you mean 'command'")):
        with pytest.raises(ContractError, match=what):
            run_avoidance(FAR, strategy=bad)
    with pytest.raises(StrategyError, match="'replan', 'reactive'"):
        run_avoidance(FAR, strategy="replann")


def test_the_declared_optional_members_are_used():
    calls = []

    class Declares(Nominal):
        name, case, joint_barrier = "declares", "mine", 4.0

        def reset(self, setup):
            calls.append(setup.t_path)

    res = run_avoidance(FAR, strategy=Declares())
    assert (res.strategy, res.case, calls) == ("declares", "mine", [TRAJECTORY_A.t_end])

    class Straight:
        def command(self, obs):
            return obs.v_nominal

    assert run_avoidance(FAR, strategy=Straight()).strategy == "Straight" and "command" in Strategy.__dict__


def test_the_joint_barrier_margin_is_an_option():
    class Pushy(Nominal):
        joint_barrier = 50.0

        def command(self, obs):
            return (obs.v_nominal[0] - 0.5, obs.v_nominal[1])  # drags the arm toward the base: q2 to its limit

    hi = RobotParams().q2_limits[1]
    for margin in (0.01, 0.1):
        res = run_avoidance(
            FAR, strategy=Pushy(), rules=replace(BOOK_RULES, control=replace(BOOK_RULES.control, barrier_margin=margin))
        )
        assert res.q[:, 1].max() < hi - 0.8 * margin


def test_the_runners_task_space_pi_peek_and_commit_are_step():
    from twolink.taskspace import TaskSpacePI

    gains = BOOK_RULES.control.task_gains  # the report's, with G
    a, b = TaskSpacePI(gains), TaskSpacePI(gains)
    rng = np.random.default_rng(3)
    for ex, ey, vx, vy in rng.normal(size=(50, 4)) * 0.1:
        b.peek(9.0, -9.0, 1.0, 1.0)  # a command that is not applied leaves nothing behind
        assert b.peek(ex, ey, vx, vy) == a.step(ex, ey, vx, vy)
        b.commit()
        assert np.array_equal(a.integral, b.integral)


@pytest.mark.parametrize("n", [-1, 0, 2.5, 2.0, True, "3", None])
def test_evaluate_refuses_a_number_of_obstacles_that_is_not_a_positive_integer(n):
    with pytest.raises(ParameterError, match=r"n \(the number of obstacles\) must be an integer >= 1"):
        evaluate(n, workers=1)


@pytest.mark.parametrize("workers", [0, 1.5, True, "2"])
def test_evaluate_and_sweep_gains_refuse_a_worker_count_that_is_not_a_positive_integer(workers):
    from twolink.gains import REPORT_GAINS_WITH_G, JointPID
    from twolink.taskspace import sweep_gains
    from twolink.trajectory import TRAJECTORY_A

    with pytest.raises(ParameterError, match="workers must be an integer >= 1"):
        evaluate(1, workers=workers)
    with pytest.raises(ParameterError, match="workers must be an integer >= 1"):
        sweep_gains(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), [10.0], [1.0], workers=workers)


def test_a_plain_class_with_only_command_works_and_sees_the_observation():
    seen = []

    class Slow:  # no name, no reset
        def command(self, obs):
            seen.append((obs.t, obs.d, len(obs.points), obs.estimate is not None))
            return 0.5 * obs.v_nominal[0], 0.5 * obs.v_nominal[1]

    res = run_avoidance(Circle(1.41, 0.43, 0.15), strategy=Slow())
    assert res.strategy == "Slow" and res.outcome in AvoidanceResult.OUTCOMES
    assert seen[0][0] == 0.0 and any(d is not None for _, d, _, _ in seen)
    assert all(est for *_, est in seen) and max(n for _, _, n, _ in seen) > 0


def test_stop_and_new_reference_answers():
    class StopAtOne:
        name = "stop at 1 s"

        def command(self, obs):
            return Stop("enough") if obs.t >= 1.0 else obs.v_nominal

    res = run_avoidance(FAR, strategy=StopAtOne())
    assert (res.outcome, res.stop_reason, res.t_stop) == ("stopped", "enough", pytest.approx(1.0))
    i = int(round(1.0 / 0.01))
    assert np.ptp(res.x[i + 20 :]) < 2e-3  # it holds still

    other = CubicTrajectory(np.array([0.0, 5.0]), np.array([[1.2, 0.9], [1.485, 0.041]]))

    class Elsewhere:
        def command(self, obs):
            return NewReference(other) if obs.k == 0 else obs.v_nominal

    res = run_avoidance(FAR, strategy=Elsewhere())
    assert res.x_ref[250] == pytest.approx(float(other(np.array([2.5]))[0][0, 0]))


def test_any_other_path():
    path = CubicTrajectory(np.array([0.0, 4.0]), np.array([[1.3, 0.9], [1.2, -0.3]]))
    res = run_avoidance(FAR, path=path)
    assert res.outcome == "reached" and res.t[-1] == pytest.approx(5.0)
    assert (res.x[-1], res.y[-1]) == (pytest.approx(1.2, abs=0.01), pytest.approx(-0.3, abs=0.01))
    c, case = random_obstacle(3, path=path)
    assert case in CASES and classify(c, path=path) == case
    with pytest.raises(ParameterError, match="t_end"):
        run_avoidance(FAR, path=lambda t: (np.zeros((len(t), 2)), np.zeros((len(t), 2))))


def test_the_report_protocol_ends_with_the_path_and_uses_the_codes_gains():
    from twolink.gains import REPORT_GAINS_WITH_G, REPORT_TASK_GAINS_WITH_G, original_code_gains

    for rules in (REPORT_RULES, BOOK_READING_RULES):
        res = run_avoidance(FAR, rules=rules)
        assert res.t[-1] == pytest.approx(TRAJECTORY_A.t_end)
    # Task5_main.m: Kpx = Kpy = 5, Kix = Kiy = 1; the joint PID whose "integral" only adds Ki to Kp
    assert REPORT_RULES.control.task_gains.Kp == (5.0, 5.0) and REPORT_RULES.control.task_gains.Ki == (1.0, 1.0)
    assert REPORT_RULES.control.joint_gains == original_code_gains(REPORT_GAINS_WITH_G)
    assert REPORT_RULES.estimate.fit_method == "kasa" and REPORT_RULES.estimate.min_points == 49
    # the earlier reading keeps eq. 30's task gains and this book's PID
    assert BOOK_READING_RULES.control.task_gains == REPORT_TASK_GAINS_WITH_G
    assert BOOK_READING_RULES.control.joint_gains == REPORT_GAINS_WITH_G
    assert not BOOK_READING_RULES.replan.report_code and BOOK_READING_RULES.replan.construction == "secant"


def test_the_report_code_plans_from_the_paths_start_and_stops_at_the_via_point():
    """Task5_main.m: findviapoint from A's fixed start, then a cubic from the current reference at the measured
    end-effector velocity to D at rest after round(|DA0| / (|DA0| + |DC|), 2) seconds, then to the goal at 5 s."""
    from twolink.geometry import report_code_via_point

    circle, _ = random_obstacle(0)
    res = run_avoidance(circle, seed=0, rules=REPORT_RULES)
    assert res.case == "avoidable" and res.t_fit is not None
    A0, goal = np.asarray(TRAJECTORY_A.positions[0]), np.asarray(TRAJECTORY_A.positions[-1])
    D = report_code_via_point(A0, goal, res.fit.circle, 0.025)
    assert res.detour.via == pytest.approx(D, abs=1e-12)
    traj = res.detour.trajectory
    l1, l2 = np.hypot(*(D - A0)), np.hypot(*(D - goal))
    assert traj.times == pytest.approx([res.t_fit, res.t_fit + round(l1 / (l1 + l2), 2), 5.0])
    assert traj.velocities[1] == pytest.approx([0.0, 0.0]) and traj.velocities[2] == pytest.approx([0.0, 0.0])
    assert traj.positions[0] == pytest.approx(TRAJECTORY_A(res.t_fit)[0], abs=1e-12)  # from the current reference
    # the code fits its 49 points at once: the fit comes 48 periods after the first reading, not later
    first = np.flatnonzero(res.d < 1000)[0]
    assert res.t_fit == pytest.approx(res.t[first] + 48 * 0.01)


# ---------------------------------------------------------------------------------- fail-safes and strategies


def test_failsafes_protect_a_strategy_that_ignores_the_obstacle():
    """Nominal returns obs.v_nominal: on every generated obstacle (all seen in time) it stops instead of colliding."""
    for seed in range(200, 240):
        circle, case = random_obstacle(seed)
        res = run_avoidance(circle, strategy=Nominal(), seed=seed, noise=0.001)
        assert res.outcome != "collided" and res.min_clearance >= 0, (seed, circle, res.stop_reason)
        if nominal_clearance(circle) < 0:
            assert res.outcome == "stopped", (seed, circle)


@pytest.mark.parametrize("strategy", ["replan", "reactive"])
def test_no_collision_over_many_random_obstacles(strategy):
    outcomes = []
    for seed in range(100, 130):
        circle, case = random_obstacle(seed)
        res = run_avoidance(circle, strategy=strategy, seed=seed, noise=0.001)
        assert res.min_clearance >= 0 and res.outcome != "collided", (seed, circle, res.stop_reason)
        outcomes.append((nominal_clearance(circle), res.outcome))
    far = [o for c, o in outcomes if c >= 0.05]
    assert far and far.count("reached") == len(far)  # no false stops here


def test_plan_detour_is_checked():
    det = plan_detour(0.0, (0.71, 1.08), (0.0, 0.0), Circle(1.4, 0.42, 0.12), (1.485, 0.041), 5.0)
    assert det is not None
    xy = det.trajectory.evaluate(np.linspace(0, 5, 200))[0]
    assert np.hypot(xy[:, 0], xy[:, 1]).min() > dead_zone_radius()
    assert det.clearance >= 0.03
    assert det.trajectory.evaluate([5.0])[0][0] == pytest.approx([1.485, 0.041])


# ---------------------------------------------------------------------------------- generator


def test_generator_is_seeded_and_labels_are_ground_truth():
    for seed in range(6):
        c, case = random_obstacle(seed)
        assert (c, case) == random_obstacle(seed)
        assert classify(c) == case


def test_generator_case_frequencies():
    cases = [random_obstacle(s, p_cases=(0.3, 0.45, 0.25))[1] for s in range(150)]
    for want, p in zip(CASES, (0.3, 0.45, 0.25)):
        n = cases.count(want)
        assert abs(n - 150 * p) < 4 * math.sqrt(150 * p * (1 - p)), (want, n)


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_generator_never_gives_up_on_other_arms(arm):
    p = RobotParams(**ARMS[arm])
    for seed in range(4):
        c, case = random_obstacle(seed, p)
        assert case == classify(c, p)


# ---------------------------------------------------------------------------------- evaluation


def test_evaluate_is_deterministic_across_workers_and_takes_objects():
    a = evaluate(4, strategies=["reactive", Nominal()], workers=1)
    b = evaluate(4, strategies=["reactive", Nominal()], workers=2)
    assert a == b and {r["strategy"] for r in a} == {"reactive", "nominal"}
    table = summarize(a)
    assert table[("nominal", "all")]["n"] == 4 and table[("nominal", "all")]["collided"] == 0.0


def test_evaluate_cache_reads_back_the_same_rows_and_keys_on_the_arguments(tmp_path):
    rows = evaluate(2, strategies=["replan"], cache=tmp_path, workers=1)
    files = list(tmp_path.glob("evaluate-*.json"))
    assert len(files) == 1 and evaluate(2, strategies=["replan"], cache=tmp_path, workers=1) == rows
    evaluate(2, strategies=["replan"], cache=tmp_path, workers=1, noise=0.0)  # other arguments: another file
    assert len(list(tmp_path.glob("evaluate-*.json"))) == 2
    files[0].write_text("{not json")  # a damaged file is recomputed and overwritten
    assert evaluate(2, strategies=["replan"], cache=tmp_path, workers=1) == rows
    assert evaluate(2, strategies=["replan"], cache=tmp_path, workers=1) == rows


def test_evaluate_with_a_cache_folder_it_cannot_write_computes_and_warns(tmp_path, monkeypatch):
    """A read-only home (the grader's sandbox) or a cache path through a file never fails the run."""
    rows = evaluate(2, strategies=["replan"], workers=1)
    (tmp_path / "file").write_text("not a folder")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "file" / "cache"))  # mkdir fails: a file is in the way
    for cache in (True, tmp_path / "file" / "twolink"):
        with pytest.warns(RuntimeWarning, match="rows not cached"):
            assert evaluate(2, strategies=["replan"], cache=cache, workers=1) == rows
    (tmp_path / "ro").mkdir()
    monkeypatch.setattr(Path, "write_text", lambda *a, **k: (_ for _ in ()).throw(PermissionError(13, "read-only")))
    with pytest.warns(RuntimeWarning, match="read-only"):
        assert evaluate(2, strategies=["replan"], cache=tmp_path / "ro", workers=1) == rows
    assert list((tmp_path / "ro").iterdir()) == []  # no temporary file left behind


# ---------------------------------------------------------------------------------- shape of the package


def _functions(stubs: bool = True):
    """Every function of the package, with its module's name; ``stubs=False`` leaves out the members a Protocol declares."""
    root = Path(av.__file__).parent
    for f in sorted(root.glob("*.py")):
        tree = ast.parse(f.read_text())
        declared = set()
        for cls in ast.walk(tree):
            if isinstance(cls, ast.ClassDef) and any(getattr(b, "id", None) == "Protocol" for b in cls.bases):
                declared.update(id(fn) for fn in cls.body)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and (stubs or id(node) not in declared):
                yield f.name, node


def test_every_parameter_is_read():
    unread = []
    for fname, fn in _functions(stubs=False):
        names = {n.id for n in ast.walk(fn) if isinstance(n, ast.Name)}
        args = fn.args
        for a in [*args.posonlyargs, *args.args, *args.kwonlyargs]:
            if a.arg not in ("self", "cls") and a.arg not in names:
                unread.append(f"{fname}:{fn.name}({a.arg})")
    assert not unread, unread


def test_modules_and_functions_are_small():
    root = Path(av.__file__).parent
    for f in root.glob("*.py"):
        assert len(f.read_text().splitlines()) <= 700, f.name
    long = [f"{n}:{fn.name}" for n, fn in _functions() if fn.end_lineno - fn.lineno + 1 > 80]
    assert not long, long


def test_the_runner_loop_is_short():
    src = inspect.getsource(av.runner.run_avoidance)
    body = src[src.index('    """', src.index('"""') + 3) :]
    assert len(body.splitlines()) <= 40
