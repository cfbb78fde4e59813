"""An instructor changes the arm in one place and rebuilds: every page must still execute.

For each arm (the course arm with m2 = 2 kg, and every arm of ``tests/arms.py``) the test copies
the repository, replaces the defaults of ``RobotParams`` in the copy's ``twolink/params.py``, and
executes every notebook of the book against that copy, as the book build does
(``TWOLINK_STATIC_BUILD=1``: the precomputed sliders draw too). Course-specific numbers may change
(nbval compares them only at the defaults); errors and failed physics assertions may not.

This is the most expensive test of ``make test``, so it runs in quick mode (``TWOLINK_QUICK=1``,
read by the chapters only through :func:`twolink.widgets.quick`: fewer Monte Carlo samples and
frames, the sliders' two ends only), caps the animations at their first frames (a ``matplotlibrc``
in the copy sets ``animation.embed_limit``) and executes the notebooks of all arms two at a time,
the longest first. ``TWOLINK_REBUILD_ARMS=m2_2kg,light`` runs only some arms.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from tests.arms import ARMS

ROOT = Path(__file__).resolve().parents[1]
ALL_ARMS: dict[str, dict[str, float]] = {"m2_2kg": {"m2": 2.0}, **ARMS}
JOBS = int(os.environ.get("TWOLINK_REBUILD_JOBS", "2"))
# Animations are the slowest thing a chapter renders, and this test checks execution, not pictures:
# past this many MB matplotlib's jshtml writer stops rendering frames (it logs that it stopped).
ANIMATION_MB = 0.2
# rough relative cost, to start the long notebooks first (any order is correct)
COST = {"01": 3, "02": 2, "03": 3, "04": 3, "05": 4}


def notebooks() -> list[Path]:
    return sorted((ROOT / "notebooks").glob("*.ipynb")) + sorted((ROOT / "book").glob("*.ipynb"))


def copy_with_arm(dest: Path, arm: dict[str, float]) -> Path:
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if (ROOT / f).is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, dest / f)
    params = dest / "twolink" / "params.py"
    src = params.read_text()
    for name, value in arm.items():
        src, n = re.subn(rf"^(    {name}: float = )[-+0-9.eE]+", rf"\g<1>{float(value)!r}", src, count=1, flags=re.M)
        assert n == 1, f"no default for {name} in twolink/params.py"
    params.write_text(src)
    for folder in ("notebooks", "book"):  # matplotlib reads ./matplotlibrc: animations keep only their first frames
        (dest / folder / "matplotlibrc").write_text(f"animation.embed_limit: {ANIMATION_MB}\n")
    return dest


def run_notebook(copy: Path, nb: Path, out_dir: Path) -> tuple[str, int, str, float]:
    env = dict(os.environ, PYTHONPATH=str(copy), TWOLINK_STATIC_BUILD="1", TWOLINK_QUICK="1")
    target = copy / nb.relative_to(ROOT)
    cmd = [
        sys.executable,
        "-m",
        "jupyter",
        "nbconvert",
        "--to",
        "notebook",
        "--execute",
        "--ExecutePreprocessor.timeout=600",
        "--output",
        str(out_dir / (target.stem + ".out.ipynb")),
        target.name,
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=target.parent, env=env, capture_output=True, text=True)
    return nb.name, proc.returncode, proc.stderr[-3000:], time.perf_counter() - t0


def arms_to_run() -> dict[str, dict[str, float]]:
    chosen = os.environ.get("TWOLINK_REBUILD_ARMS")
    if not chosen:
        return ALL_ARMS
    return {k: ALL_ARMS[k] for k in chosen.split(",")}


def test_params_defaults_can_be_replaced(tmp_path):
    copy = copy_with_arm(tmp_path, ARMS["light"])
    env = dict(os.environ, PYTHONPATH=str(copy))
    code = "from twolink import RobotParams; p = RobotParams(); print(p.L1, p.m2, p.friction)"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=copy, capture_output=True, text=True, check=True).stdout
    assert out.split() == [repr(ARMS["light"][k]) for k in ("L1", "m2", "friction")]


@pytest.mark.slow
def test_book_executes_for_every_arm(tmp_path):
    arms = arms_to_run()
    jobs = []
    for name, arm in arms.items():
        copy = copy_with_arm(tmp_path / name, arm)
        out = tmp_path / f"{name}-out"
        out.mkdir()
        jobs += [(name, copy, nb, out) for nb in notebooks()]
    jobs.sort(key=lambda j: -COST.get(j[2].name[:2], 1))
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=JOBS) as pool:
        results = list(pool.map(lambda j: (j[0], *run_notebook(j[1], j[2], j[3])), jobs))
    wall = time.perf_counter() - t0
    times = ", ".join(f"{arm}/{nb[:2]} {t:.0f}s" for arm, nb, _, _, t in results)
    print(f"\nrebuild over {len(arms)} arms: {wall:.0f} s wall ({times})")
    failed = [f"arm {arm} ({arms[arm]}), {nb}:\n{err}" for arm, nb, rc, err, _ in results if rc != 0]
    assert not failed, "\n\n".join(failed)
