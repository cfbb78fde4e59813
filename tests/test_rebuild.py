"""An instructor changes the arm in one place and rebuilds: every page must still execute.

For an arm drawn from the sensible ranges of ``tests/arms.py`` (seeded: ``arm07`` is always the same
arm) the test copies the repository, replaces the defaults of ``RobotParams`` in the copy's
``twolink/params.py`` (joint limits included), and executes notebooks of the book against that copy,
as the book build does (``TWOLINK_STATIC_BUILD=1``: the precomputed sliders draw too).
Course-specific numbers may change (nbval compares them only at the defaults); errors and failed
physics assertions may not.

``make test`` executes every notebook once (nbval, at the defaults) and once more here, in quick
mode, under one drawn arm: :data:`ROTATION` gives each notebook its own seed, and the notebooks that
track trajectory A get arms whose workspace A leaves. Quick mode (``TWOLINK_QUICK=1``, read
by the chapters only through :func:`twolink.widgets.quick`) means fewer Monte Carlo samples and only
each precomputed slider's two ends, and figures are not rasterized
(:func:`tests.kernels.no_figures_ipythondir`; the precomputed sliders' frames are). ``make test-arms``
(``TWOLINK_REBUILD=all``) executes every notebook under every arm of ``tests/arms.py`` (24 arms, 144
executions), for a change to the chapters' asserts or to an arm-dependent part of the package.
``TWOLINK_REBUILD_ARMS=arm04,arm06`` with ``TWOLINK_REBUILD=all`` runs only some arms, and
``TWOLINK_REBUILD_NOTEBOOKS=03,04`` only some notebooks (in either mode). The copies get the numba
cache of this repository (same sources, so numba reuses it).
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

import numpy as np
import pytest

from tests.arms import ARMS, partly_unreachable, start_beyond_limit
from tests.kernels import no_figures_ipythondir
from twolink import RobotParams

ROOT = Path(__file__).resolve().parents[1]
ALL_ARMS: dict[str, dict[str, object]] = ARMS
JOBS = int(os.environ.get("TWOLINK_REBUILD_JOBS", "2"))
# rough relative cost, to start the long notebooks first (any order is correct)
COST = {"01": 3, "02": 2, "03": 3, "04": 3, "05": 4}
#: The arm each notebook is executed with in ``make test``: a different seed for each notebook;
#: the notebooks that run trajectory A (Chapters 3 to 5 and the reproduction page) get arms whose
#: workspace A leaves (its middle lies in their dead zone), and the kinds a course sets on purpose are
#: spread over them: Chapter 1 a frictionless arm, Chapter 2 equal links, Chapters 3 to 5 arms whose
#: start pose at A lies beyond a joint limit (Chapter 4's with equal links and no friction too), the
#: reproduction page equal links.
ROTATION = {"01": "arm03", "02": "arm24", "03": "arm16", "04": "arm20", "05": "arm19", "reproduction": "arm21"}


def short_name(nb: Path) -> str:
    """A chapter's number ("01") or, for a back-matter page, its name ("reproduction"): the keys of ROTATION and COST."""
    return nb.stem[:2] if nb.stem[:2].isdigit() else nb.stem


def notebooks() -> list[Path]:
    return sorted((ROOT / "notebooks").glob("*.ipynb")) + sorted((ROOT / "book").glob("*.ipynb"))


def copy_with_arm(dest: Path, arm: dict[str, object]) -> Path:
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if (ROOT / f).is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, dest / f)
    params = dest / "twolink" / "params.py"
    src = params.read_text()
    for name, value in arm.items():
        if isinstance(value, tuple):  # the joint limits: "q1_limits: tuple[float, float] = (lo, hi)"
            new, pattern = f"({float(value[0])!r}, {float(value[1])!r})", rf"^(    {name}: tuple\[float, float\] = )\(.*\)$"
        else:
            new, pattern = f"{float(value)!r}", rf"^(    {name}: float = )[-+0-9.eE]+"
        src, n = re.subn(pattern, lambda m, new=new: m.group(1) + new, src, count=1, flags=re.M)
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
    err = proc.stderr[-3000:] if proc.returncode else not_yet(out_dir / (target.stem + ".out.ipynb"))
    return nb.name, proc.returncode or int(bool(err)), err, time.perf_counter() - t0


#: Exercises whose worked answer is a choice made for the course's arm (gains, a strategy), not computed from the arm.
SPECIFICATIONS = ("2.6", "4.6", "5.5")


def not_yet(executed: Path) -> str:
    """The verdicts of the executed notebook's check cells that are not "correct." (but the specifications'): on any
    arm, each worked answer is computed from the notebook's arm, and ``check(id, answer, arm)`` judges it on that arm."""
    import nbformat

    lines = []
    for cell in nbformat.read(executed, as_version=4).cells:
        for out in cell.get("outputs", []) if cell.cell_type == "code" else []:
            for line in out.get("text", "").splitlines():
                m = re.match(r"Exercise (\d+\.\d+) \(.*?\): not yet", line)
                if m and m.group(1) not in SPECIFICATIONS:
                    lines.append(line)
    return "\n".join(lines)


def arms_to_run() -> dict[str, dict[str, object]]:
    chosen = os.environ.get("TWOLINK_REBUILD_ARMS")
    if not chosen:
        return ALL_ARMS
    return {k: ALL_ARMS[k] for k in chosen.split(",")}


def jobs_to_run() -> list[tuple[str, Path]]:
    """(arm, notebook) pairs: the rotation, or with ``TWOLINK_REBUILD=all`` every arm with every notebook."""
    chosen = os.environ.get("TWOLINK_REBUILD_NOTEBOOKS")
    nbs = [nb for nb in notebooks() if not chosen or short_name(nb) in chosen.split(",")]
    if os.environ.get("TWOLINK_REBUILD", "") == "all":
        return [(arm, nb) for arm in arms_to_run() for nb in nbs]
    return [(ROTATION[short_name(nb)], nb) for nb in nbs]


def test_params_defaults_can_be_replaced(tmp_path):
    arm = ARMS["arm02"]
    copy = copy_with_arm(tmp_path, arm)
    env = dict(os.environ, PYTHONPATH=str(copy))
    code = "from twolink import RobotParams; p = RobotParams(); print(repr(p.__dict__))"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=copy, capture_output=True, text=True, check=True).stdout
    got = eval(out)  # a dict of floats and tuples of floats
    assert got == {**got, **arm} and got["g"] == 9.8  # every drawn field replaced, g kept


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


def test_the_rotation_gives_every_notebook_its_own_drawn_arm():
    keys = {short_name(nb) for nb in notebooks()}
    assert keys == set(ROTATION), f"notebooks {sorted(keys)} vs rotation {sorted(ROTATION)}"
    assert len(set(ROTATION.values())) == len(ROTATION) and set(ROTATION.values()) <= set(ALL_ARMS)
    # the chapters that track A and B meet an arm whose workspace A leaves
    assert all(partly_unreachable(ARMS[ROTATION[k]])["A"] > 0 for k in ("03", "04", "05", "reproduction"))
    # and the kinds a course sets: no friction, equal links, a start beyond a joint limit
    assert ARMS[ROTATION["01"]]["friction"] == 0.0 and ARMS[ROTATION["02"]]["L1"] == ARMS[ROTATION["02"]]["L2"]
    assert all(start_beyond_limit(RobotParams(**ARMS[ROTATION[k]])) > 0 for k in ("03", "04", "05"))


def test_the_drawn_arms_cover_the_ranges_and_leave_the_workspace():
    """At least 24 arms, all valid, some with A partly out of reach, some of each kind a course sets; the ranges are met."""
    from tests.arms import RANGES, START_BEYOND_DEG

    assert len(ARMS) >= 24
    frac = {name: partly_unreachable(arm) for name, arm in ARMS.items()}
    n_A = sum(f["A"] > 0 for f in frac.values())
    n_any = sum(f["A"] > 0 or f["B"] > 0 for f in frac.values())
    beyond = [start_beyond_limit(RobotParams(**arm)) for arm in ARMS.values()]
    n_equal = sum(arm["L1"] == arm["L2"] for arm in ARMS.values())
    n_free = sum(arm["friction"] == 0.0 for arm in ARMS.values())
    n_beyond = sum(b > 0 for b in beyond)
    print(
        f"\n{n_A} of {len(ARMS)} drawn arms leave the workspace along A, {n_any} along A or B; "
        f"{n_equal} have equal links, {n_free} no friction, {n_beyond} a start pose at A beyond a joint limit"
    )
    assert 0 < n_A < len(ARMS) and all(f["A"] < 1 and f["B"] < 1 for f in frac.values())
    assert n_equal >= 3 and n_free >= 3 and n_beyond >= 3 and max(beyond) <= START_BEYOND_DEG
    for arm in ARMS.values():
        p = RobotParams(**arm)
        (q1lo, q1hi), (q2lo, q2hi) = np.degrees(p.limits)
        drawn = {  # each drawn quantity, recovered from the arm (to the rounding of draw_arm)
            "L1": [p.L1],
            "L2_over_L1": [p.L2 / p.L1],
            "m1": [p.m1],
            "m2": [p.m2],
            "rc_over_L": [p.rc1 / p.L1, p.rc2 / p.L2],
            "I_over_mL2": [p.I1 / (p.m1 * p.L1**2), p.I2 / (p.m2 * p.L2**2)],
            "friction": [p.friction],
            "q1_lo_deg": [q1lo],
            "q1_hi_deg": [q1hi],
            "q2_lo_deg": [q2lo],
            "q2_hi_deg": [q2hi],
        }
        assert set(drawn) == set(RANGES)
        for key, values in drawn.items():
            lo, hi = RANGES[key]
            tol = 0.06 if key.endswith("deg") else 0.01 * (hi - lo)
            assert all(lo - tol <= v <= hi + tol for v in values), (key, values, arm)
