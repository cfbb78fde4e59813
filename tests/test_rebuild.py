"""An instructor changes the arm in one place and rebuilds: every page must still execute.

For an arm (the course arm with m2 = 2 kg, or an arm of ``tests/arms.py``) the test copies the
repository, replaces the defaults of ``RobotParams`` in the copy's ``twolink/params.py``, and
executes notebooks of the book against that copy, as the book build does
(``TWOLINK_STATIC_BUILD=1``: the precomputed sliders draw too). Course-specific numbers may change
(nbval compares them only at the defaults); errors and failed physics assertions may not.

``make test`` executes every notebook once (nbval, at the defaults) and once more here, in quick
mode, under one other arm: :data:`ROTATION` gives each notebook its arm, so that every arm
serves. Quick mode (``TWOLINK_QUICK=1``, read by the chapters only through
:func:`twolink.widgets.quick`) means fewer Monte Carlo samples and only each precomputed
slider's two ends, and figures are not rasterized (:func:`tests.kernels.no_figures_ipythondir`;
the precomputed sliders' frames are). ``make test-arms`` (``TWOLINK_REBUILD=all``) executes every notebook under
every arm: 24 executions, for a change to the chapters' asserts or to an arm-dependent part of
the package. ``TWOLINK_REBUILD_ARMS=m2_2kg,light`` with ``TWOLINK_REBUILD=all`` runs only some
arms. The copies get the numba cache of this repository (same sources, so numba reuses it).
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
from tests.kernels import no_figures_ipythondir

ROOT = Path(__file__).resolve().parents[1]
ALL_ARMS: dict[str, dict[str, float]] = {"m2_2kg": {"m2": 2.0}, **ARMS}
JOBS = int(os.environ.get("TWOLINK_REBUILD_JOBS", "2"))
# rough relative cost, to start the long notebooks first (any order is correct)
COST = {"01": 3, "02": 2, "03": 3, "04": 3, "05": 4}
#: The arm each notebook is executed with in ``make test``: every arm serves, and the chapters
#: most sensitive to the arm (stability and gains, joint limits, the obstacle generator) get the
#: arms that differ most from the course's.
ROTATION = {"01": "heavy", "02": "light", "03": "long_forearm", "04": "m2_2kg", "05": "long_forearm", "reproduction": "light"}


def short_name(nb: Path) -> str:
    """A chapter's number ("01") or, for a back-matter page, its name ("reproduction"): the keys of ROTATION and COST."""
    return nb.stem[:2] if nb.stem[:2].isdigit() else nb.stem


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
    numba_cache = ROOT / "twolink" / "__pycache__"
    for f in [*numba_cache.glob("*.nbi"), *numba_cache.glob("*.nbc")]:  # keyed by the source's content: still valid
        (dest / "twolink" / "__pycache__").mkdir(exist_ok=True)
        shutil.copy2(f, dest / "twolink" / "__pycache__" / f.name)
    return dest


def run_notebook(copy: Path, nb: Path, out_dir: Path) -> tuple[str, int, str, float]:
    env = dict(os.environ, PYTHONPATH=str(copy), TWOLINK_STATIC_BUILD="1", TWOLINK_QUICK="1", IPYTHONDIR=no_figures_ipythondir())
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


def jobs_to_run() -> list[tuple[str, Path]]:
    """(arm, notebook) pairs: the rotation, or with ``TWOLINK_REBUILD=all`` every arm with every notebook."""
    if os.environ.get("TWOLINK_REBUILD", "") == "all":
        return [(arm, nb) for arm in arms_to_run() for nb in notebooks()]
    return [(ROTATION[short_name(nb)], nb) for nb in notebooks()]


def test_params_defaults_can_be_replaced(tmp_path):
    copy = copy_with_arm(tmp_path, ARMS["light"])
    env = dict(os.environ, PYTHONPATH=str(copy))
    code = "from twolink import RobotParams; p = RobotParams(); print(p.L1, p.m2, p.friction)"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=copy, capture_output=True, text=True, check=True).stdout
    assert out.split() == [repr(ARMS["light"][k]) for k in ("L1", "m2", "friction")]


@pytest.mark.slow
def test_book_executes_for_other_arms(tmp_path):
    jobs = []
    copies: dict[str, Path] = {}
    for name, nb in jobs_to_run():
        if name not in copies:
            copies[name] = copy_with_arm(tmp_path / name, ALL_ARMS[name])
            (tmp_path / f"{name}-out").mkdir()
        jobs.append((name, copies[name], nb, tmp_path / f"{name}-out"))
    jobs.sort(key=lambda j: -COST.get(short_name(j[2]), 1))
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=JOBS) as pool:
        results = list(pool.map(lambda j: (j[0], *run_notebook(j[1], j[2], j[3])), jobs))
    wall = time.perf_counter() - t0
    times = ", ".join(f"{arm}/{nb[:2]} {t:.0f}s" for arm, nb, _, _, t in results)
    print(f"\nrebuild of {len(jobs)} notebooks over {len(copies)} arms: {wall:.0f} s wall ({times})")
    failed = [f"arm {arm} ({ALL_ARMS[arm]}), {nb}:\n{err}" for arm, nb, rc, err, _ in results if rc != 0]
    assert not failed, "\n\n".join(failed)


def test_the_rotation_gives_every_notebook_an_arm_and_uses_every_arm():
    keys = {short_name(nb) for nb in notebooks()}
    assert keys == set(ROTATION), f"notebooks {sorted(keys)} vs rotation {sorted(ROTATION)}"
    assert set(ROTATION.values()) == set(ALL_ARMS)
