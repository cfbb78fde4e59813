"""Hidden tests of Chapter 2 (Task 2): the student's Ziegler–Nichols sweep on arms and holds the grader chooses, each
tuning rule on other (Ku, Tu), the runs with and without G on other arms, one explanation."""

import functools

import numpy as np

from instructor.hidden.api import Item, random_arm
from instructor.hidden.arms import damped_arm
from twolink import batch
from twolink.batch import joint_tracking_metrics
from twolink.control import _tuning_table, effective_inertia, predicted_ultimate
from twolink.errors import SimulationDiverged
from twolink.gains import REPORT_GAINS_MODEL_FREE, REPORT_GAINS_WITH_G, JointPID
from twolink.sim import simulate
from twolink.trajectory import JOINT_TRAJECTORY

NOTEBOOK = "02_joint_pid"
RULES = ("ZN P", "ZN PI", "ZN PID", "ZN no overshoot", "Tyreus-Luyben PI", "Tyreus-Luyben PID")
RTOL_SWEEP = 0.03


def eq_ku(p, joint, hold):
    """eq-ku's 2 J_eff / T for joint ``joint`` of the arm p at q = (0, 0), the other joint free."""
    return 2 * float(effective_inertia((0.0, 0.0), joint, "free", p)) / hold


@functools.lru_cache(maxsize=64)  # the case search and the expected value share each sweep (a RobotParams is frozen)
def swept(p, joint, hold):
    """(Ku, Tu) of the P-only experiment on joint ``joint`` of the arm p, other joint free, from q = (0, 0): the package's
    sweep over 0.5-6 times eq-ku (``tests/test_batch.py`` checks it against the exact sampled map)."""
    guess = eq_ku(p, joint, hold)
    s = batch.ku_sweep(np.linspace(0.5 * guess, 6.0 * guess, 1101), joint, hold=hold, params=p)
    return float(s.Ku), float(s.Tu)


def sweep_cases(rng):
    """Both joints of an arm of the book's ranges at the course's 10 ms hold (where eq-ku holds) and of two light,
    damped arms at 20-40 ms holds, on each of which eq-ku is off by more than 10 % for both joints."""
    cases = [(random_arm(rng), joint, 0.01) for joint in (1, 2)]
    while len(cases) < 6:
        p, hold = damped_arm(rng)
        pair = [(p, joint, hold) for joint in (1, 2)]
        if all(np.isfinite(ku := swept(*c)[0]) and ku > 1.1 * eq_ku(*c) for c in pair):
            cases += pair
    return cases


RTOL_RULES = 0.02  # two-digit roundings of the factors pass (Ti = 0.83 Tu, Kp = 0.45 Ku for Ku/2.2); a wrong factor does not


def rule_cases(rule):
    """Random (Ku, Tu, rule) for one rule: Ku 10-1000 N m s/rad and Tu 5-100 ms per joint."""
    return lambda rng, n=4: [(tuple(rng.uniform(10.0, 1000.0, 2)), tuple(rng.uniform(0.005, 0.1, 2)), rule) for _ in range(n)]


def rule_item(rule):
    """One rule of zn_gains, worth its share of the points: a wrong row costs that row only."""
    return Item(
        id="2.zn_gains." + rule.replace(" ", "_").replace("-", "_"),
        points=0.5,
        describe=f"zn_gains, rule {rule!r}, on random (Ku, Tu) per joint (each gain within {RTOL_RULES:.0%})",
        function="zn_gains",
        cases=rule_cases(rule),
        expected=lambda Ku, Tu, rule: _tuning_table(Ku, Tu)[rule],
        atol=1e-9,
        rtol=RTOL_RULES,
    )  # forbidden: what expected calls (_tuning_table and its rule), derived


Q0 = np.radians([30.0, 75.0])  # the start of the report's joint trajectory


def track_cases(rng, n_arms=2):
    """The report's gains model-free and with G, on other arms on which neither run diverges (the report's gains are
    unstable on some): a track that ignores gc, or the arm it is given, fails one of them."""
    cases = []
    while len(cases) < 2 * n_arms:
        p = random_arm(rng)
        pair = [(g, gc, p) for g, gc in ((REPORT_GAINS_MODEL_FREE, False), (REPORT_GAINS_WITH_G, True))]
        if all(expected_track(*c)[0] is not None for c in pair):
            cases += pair
    return cases


def expected_track(gains, gc, p):
    """The package's run of Task 2 on the arm p, and its metrics; (None, None) if it diverged."""
    try:
        res = simulate(Q0, 5.0, controller=JointPID(gains, gravity_compensation=gc), reference=JOINT_TRAJECTORY, params=p)
    except SimulationDiverged:
        return None, None
    return res, joint_tracking_metrics(res)


ITEMS = [
    Item(
        id="2.sweep",
        points=3,
        describe="ultimate(p, joint, hold): your sweep's (K_u, T_u) on an arm of the book's ranges at a 10 ms hold and on "
        f"light, damped arms at 20-40 ms holds, where eq-ku is off by over 10 % (each within {RTOL_SWEEP:.0%})",
        function="ultimate",
        cases=sweep_cases,
        expected=swept,
        reference=(batch._find_ultimate_gain, predicted_ultimate),  # the package's sweep and eq-ku; not its experiment
        atol=0.0,
        rtol=RTOL_SWEEP,
    ),
    *(rule_item(rule) for rule in RULES),
    Item(
        id="2.track",
        points=2,
        describe="track(gains, gc, p): the report's gains model-free and with G on other arms; the run and its metrics "
        "(to 1e-6 relative: the model-free run sags, the one with G does not)",
        function="track",
        cases=track_cases,
        expected=expected_track,
        reference=(),  # plumbing: the student's track is meant to call simulate and JointPID, so nothing is forbidden
        atol=1e-9,
        rtol=1e-6,
    ),
    Item(
        id="2.why",
        points=2,
        describe="Task 2 explained: why the model-free arm sags (G/Kp, G/Ki, Kp/Ki) and why it does not with G",
        manual_cell="task2-why-sag",
    ),
]
