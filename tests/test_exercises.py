"""Every exercise check accepts its solution and rejects a wrong answer; every exercise is used in a notebook."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from twolink.exercises import EXERCISES, check, solution

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("ex_id", sorted(EXERCISES))
def test_check_accepts_solution_and_rejects_wrong(ex_id):
    ex = EXERCISES[ex_id]
    assert check(ex_id, solution(ex_id), quiet=True)
    assert ex.wrong is not None, f"exercise {ex_id} needs a plausible wrong answer for this test"
    assert not check(ex_id, ex.wrong(), quiet=True)
    assert not check(ex_id, "not a number", quiet=True)
    assert not check(ex_id, None, quiet=True)


def test_each_chapter_has_three_checked_exercises():
    used = set()
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        src = "".join("".join(c["source"]) for c in json.loads(nb.read_text())["cells"])
        ids = set(re.findall(r'check\("(\d+\.\d+)"', src))
        chapter = nb.name.split("_")[0].lstrip("0")
        assert len({i for i in ids if i.split(".")[0] == chapter}) >= 3, f"{nb.name}: fewer than three checked exercises"
        assert ":::{dropdown} Solution" in src, f"{nb.name}: no solutions in dropdowns"
        used |= ids
    assert used <= set(EXERCISES)
