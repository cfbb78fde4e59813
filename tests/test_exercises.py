"""The exercise checks are honest: the instructor's solution passes, a plausible wrong answer and every guess fail,
no code exercise is passed by a wrapper of the package's own function, and the feedback is what a student needs.

The solutions and wrong answers live in ``instructor/solutions`` (not in the package a student installs).
"""

from __future__ import annotations

import io
import json
import re
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest

import twolink.exercises as exercises
from instructor.solutions import SOLUTIONS, WRONG
from twolink import RobotParams, dynamics
from twolink.exercises import check, describe, exercise_ids, verdict
from twolink.exercises._base import _REGISTRY

ROOT = Path(__file__).resolve().parents[1]
GUESSES = (True, False, None, 1, "yes")
CODE = [i for i in exercise_ids() if _REGISTRY[i].is_code]
SPECS = [i for i in exercise_ids() if _REGISTRY[i].judge is not None]


def printed(ex_id, answer) -> str:
    out = io.StringIO()
    with redirect_stdout(out):
        assert check(ex_id, answer) is None  # a notebook cell echoes nothing
    return out.getvalue()


def test_every_exercise_has_a_solution_and_a_wrong_answer():
    assert sorted(SOLUTIONS) == sorted(WRONG) == sorted(exercise_ids())


@pytest.mark.parametrize("ex_id", exercise_ids())
def test_solution_passes_wrong_answer_and_guesses_fail(ex_id):
    assert verdict(ex_id, SOLUTIONS[ex_id]()) is None
    assert verdict(ex_id, WRONG[ex_id]()) is not None
    for guess in GUESSES:
        assert verdict(ex_id, guess) is not None, f"{ex_id} is passed by the guess {guess!r}"


VALUES = [i for i in exercise_ids() if not _REGISTRY[i].is_code and _REGISTRY[i].judge is None]
#: Value exercises whose every number is given in the question, so that no arm enters the answer.
ARM_FREE = {"2.8": "Kp, J, dt and the hold are given", "4.1": "the reference, the position and the gains are given"}


@pytest.mark.parametrize("ex_id", VALUES)
def test_a_value_exercise_is_checked_on_the_readers_arm(ex_id):
    """check(id, answer, p) computes the answer for the arm p: a drawn arm's answer is right there and wrong on the
    course's arm (the default), but for the exercises that give every number."""
    from tests.arms import ARMS

    other = RobotParams(**ARMS["arm03"])
    ex = _REGISTRY[ex_id]
    answer = ex.expected(other)
    assert verdict(ex_id, answer, other) is None
    assert (verdict(ex_id, answer) is None) == (ex_id in ARM_FREE), (ex_id, answer, ex.expected(RobotParams()))
    assert "correct." in printed_on(ex_id, answer, other)


def printed_on(ex_id, answer, p) -> str:
    out = io.StringIO()
    with redirect_stdout(out):
        check(ex_id, answer, p)
    return out.getvalue()


def test_check_refuses_an_arm_that_is_not_a_robot():
    from twolink.errors import ParameterError

    with pytest.raises(ParameterError, match="a RobotParams"):
        check("1.1", [1.0, 2.0], (1.0, 0.6))


@pytest.mark.parametrize("ex_id", CODE)
def test_a_wrapper_of_the_package_reference_fails(ex_id):
    reference = _REGISTRY[ex_id].expected()

    def wrapper(*args):
        return reference(*args)

    off = verdict(ex_id, wrapper)
    assert off is not None and "the function this exercise asks you to write" in off, off
    assert verdict(ex_id, reference) is not None


def test_the_wrapper_of_the_brief_names_the_function():
    off = verdict("1.4", lambda q, p: dynamics.mass_matrix(q, p))
    assert off == "your function calls twolink.dynamics.mass_matrix, the function this exercise asks you to write"
    m = dynamics.mass_matrix

    def hidden(q, p):  # the same, through a name of the reader's
        return np.array(m(q, p))

    assert "twolink.dynamics.mass_matrix" in verdict("1.4", hidden)


def test_code_exercises_are_checked_on_other_arms():
    course = RobotParams()
    for ex_id in ("1.4", "1.5", "1.6", "3.6", "3.7", "5.1"):
        rng = np.random.default_rng(12345)
        arms = [next(a for a in _REGISTRY[ex_id].cases(rng) if isinstance(a, RobotParams)) for _ in range(20)]
        assert any(a != course for a in arms) and any(a == course for a in arms), ex_id


def test_specifications_refuse_the_books_answers():
    from twolink.avoidance import Reactive
    from twolink.control import design_gains
    from twolink.gains import TaskPIGains

    assert "design_gains" in verdict("2.6", design_gains(RobotParams()))
    assert "at most 100/s" in verdict("4.6", TaskPIGains(Kp=(200.0, 100.0), Ki=(0.0, 0.0)))
    assert "book's Reactive" in verdict("5.5", Reactive())

    class Wrapped:
        def __init__(self):
            self.inner = Reactive()

        def command(self, obs):
            return self.inner.command(obs)

    with redirect_stdout(io.StringIO()):
        off = verdict("5.5", Wrapped())
    assert "twolink.avoidance.reactive.Reactive.command" in off


def test_a_blank_says_what_to_write_and_gives_no_hint():
    for ex_id in exercise_ids():
        text = printed(ex_id, None)
        assert text.count("\n") == 1 and "not yet" in text and "Hint" not in text, text
        assert f"Write {_REGISTRY[ex_id].ask}." in text


def test_a_right_answer_prints_one_line():
    assert printed("1.1", SOLUTIONS["1.1"]()) == "Exercise 1.1 (gravity torques at q = (45, 0) deg): correct.\n"


def test_a_code_blank_is_not_yet():
    def inertia_matrix(q, p):
        """A(q)."""
        # YOUR CODE HERE

    text = printed("1.4", inertia_matrix)
    assert "not yet" in text and "returned None" in text and "Hint" not in text and "inertia_matrix(q, p) -> A" in text


def test_a_wrong_answer_gets_the_likely_mistake_or_the_hint():
    text = printed("1.1", WRONG["1.1"]())  # a known mistake: named, and no general hint after it
    assert "45 rad" in text and "radians" in text and "factor" not in text and "Hint:" not in text
    assert "Hint:" in printed("1.1", [1.0, 2.0])
    assert "transposed" in verdict("1.5", WRONG["1.5"]())
    assert "frictionless run" in verdict("1.2", WRONG["1.2"]())
    assert "model minus the plant" in verdict("1.3", WRONG["1.3"]())
    assert "degrees where radians" in verdict("3.6", lambda x, y, p: np.degrees(SOLUTIONS["3.6"]()(x, y, p)))


def test_a_named_mistake_gets_no_hint_that_points_elsewhere():
    """A recognised slip is named and the exercise's general hint (about another cause) is left out."""
    ku = 2 * SOLUTIONS["2.1"]()  # 2J/T: the ultimate gain, not the deadbeat one
    text = printed("2.1", ku)
    assert "K_u = 2J/T" in text and "Hint" not in text and "Which inertia" not in text
    assert "joint 1 locked" in printed("2.1", WRONG["2.1"]()) and "Hint" not in printed("2.1", WRONG["2.1"]())
    map_point = SOLUTIONS["5.1"]()
    text = printed("5.1", lambda q, d, theta, p: (1000.0, 1000.0) if d >= 1000 else map_point(q, d, theta, p))
    assert "the answer is None" in text and "end-effector" not in text
    assert "Hint" in printed("2.1", 0.7 * SOLUTIONS["2.1"]())  # an answer that is only off keeps the hint


def test_an_array_where_none_is_due_is_a_clear_verdict():
    def always_a_point(q, d, theta, p):
        return np.array(SOLUTIONS["5.1"]()(q, min(d, 0.3), theta, p))

    assert "nothing is in range here" in verdict("5.1", always_a_point)


def test_hints_do_not_print_formulas():
    for ex_id in exercise_ids():
        hint = _REGISTRY[ex_id].hint
        assert hint, ex_id
        assert not re.search(r"[A-Za-z_]\w* = [^,;]*[*/^+]", hint), f"{ex_id}'s hint prints a formula: {hint}"


def test_the_package_hands_out_no_answer():
    assert not hasattr(exercises, "solution") and not hasattr(exercises, "EXERCISES")
    assert set(exercises.__all__) == {"check", "verdict", "describe", "exercise_ids"}
    assert describe("1.4").startswith("Exercise 1.4 (")


def notebook_sources() -> dict[str, list[dict]]:
    return {nb.name: json.loads(nb.read_text())["cells"] for nb in sorted((ROOT / "notebooks").glob("*.ipynb"))}


def test_every_exercise_is_checked_in_its_chapter():
    used = set()
    for name, cells in notebook_sources().items():
        src = "".join("".join(c["source"]) for c in cells)
        ids = set(re.findall(r'check\("(\d+\.\d+)"', src))
        chapter = name.split("_")[0].lstrip("0")
        assert len({i for i in ids if i.split(".")[0] == chapter}) >= 3, f"{name}: fewer than three checked exercises"
        assert ":::{dropdown} Solution" in src, f"{name}: no solutions in dropdowns"
        used |= ids
    assert used == set(exercise_ids())


WHY = {"ex-1_3-why": "01_equations_of_motion.ipynb", "ex-4_3-why": "04_task_space_pi.ipynb"}


@pytest.mark.parametrize("grade_id", sorted(WHY))
def test_why_questions_have_an_answer_cell(grade_id):
    cells = notebook_sources()[WHY[grade_id]]
    meta = [c["metadata"].get("nbgrader", {}) for c in cells if c["cell_type"] == "markdown"]
    found = [m for m in meta if m.get("grade_id") == grade_id]
    assert found == [
        {
            "grade_id": grade_id,
            "solution": True,
            "grade": True,
            "points": 1,
            "task": False,
            "locked": False,
            "schema_version": 3,
            "cell_type": "markdown",
        }
    ]


def test_a_strategy_is_never_refused_for_its_name():
    """Exercise 5.5 judges a strategy by what it does and what it calls, not by its class's name."""
    mine = type(SOLUTIONS["5.5"]())
    renamed = type("PotentialField", (), {k: v for k, v in vars(mine).items() if k not in ("__dict__", "__weakref__")})
    assert verdict("5.5", renamed()) is None


def test_the_forbidden_set_is_derived_from_the_reference():
    """What the reference calls, into the kernels; the kernels that copy it and their compiled callers; no plumbing."""
    from twolink import dynamics, geometry
    from twolink.exercises._watch import derive, dotted

    names = {dotted(f) for f in derive(dynamics.mass_matrix)}
    assert {"twolink.dynamics._inertia_terms", "twolink._core.accel", "twolink._core.rk4", "twolink._core.run_batch"} <= names
    assert not any(n.startswith(("twolink._validate", "twolink.params", "twolink.errors")) for n in names)
    assert {dotted(f) for f in derive(geometry.via_point)} >= {"twolink.geometry.tangent_angles"}


def _box():
    from twolink import _core, dynamics

    return {"mm": dynamics.mass_matrix, "accel": _core.accel}


BOX = _box()  # out of sight of the look at the names a function uses


class _Late(list):
    def __iter__(self):
        return iter(BOX["mm"](*self.args).tolist())


def _late(q, p):
    late = _Late()
    late.args = (q, p)
    return late


def _through_the_kernel(q, p):
    P = p.as_array()
    a0 = np.array(BOX["accel"](P, q[0], q[1], 0.0, 0.0, 0.0, 0.0, False, False))
    cols = [np.array(BOX["accel"](P, q[0], q[1], 0.0, 0.0, *e, False, False)) - a0 for e in ((1.0, 0.0), (0.0, 1.0))]
    return np.linalg.inv(np.column_stack(cols))


def _renamed():
    import types

    mm = BOX["mm"]
    return types.FunctionType(mm.__code__.replace(co_name="mine", co_firstlineno=1), mm.__globals__, "mine", mm.__defaults__)


def _switched_off(q, p):
    import sys

    sys.setprofile(None)
    return BOX["mm"](q, p)


@pytest.mark.parametrize(
    "answer", [_late, _through_the_kernel, _renamed(), _switched_off], ids=["lateiter", "kernel", "renamed", "off"]
)
def test_the_checks_watch_as_the_grader_does(answer):
    """The formative checks use the grader's watcher: the same ways around it fail here too."""
    why = verdict("1.4", answer)
    assert why is not None and any(s in why for s in ("calls twolink.", "is twolink.", "could not be checked")), why
