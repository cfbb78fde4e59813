"""The statistical evaluation: every strategy on the same seeded random obstacles, and a summary table.

:func:`evaluate` accepts the built-in strategies by name and any strategy object (a class with
``command(obs)``); each run depends only on its seed, so the rows are the same for any number of
worker processes and from run to run. They are statistics, not physics: on another machine (another
BLAS kernel, another CPU's vector unit) the last bits of a fit or a solve differ, and a run that
ends within a hair of a threshold (the time limit, a fail-safe distance) can end the other way.
:func:`within_runs` compares counts with a stated tolerance in runs, for the book's checked cells.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import pickle
import warnings
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from .._validate import instance_of, params_or_default, whole_number
from ..control import design_gains
from ..errors import ParameterError
from ..trajectory import TRAJECTORY_A
from ._shared import CASES
from .runner import BOOK_RULES, AvoidanceResult, Rules, run_avoidance
from .scenarios import nominal_clearance, random_obstacle

__all__ = ["evaluate", "summarize", "within_runs", "FALSE_STOP_CLEARANCE"]

#: Obstacles the undisturbed arm never comes within this distance of (m): stopping for them is a false stop.
FALSE_STOP_CLEARANCE = 0.05


_RESULT_KEYS = ("strategy", "outcome", "stop_reason", "min_clearance", "min_tip_distance", "t_goal")


def _one(args):
    seed, strategies, noise, p, path, rules = args
    circle, case = random_obstacle(seed, p, path=path)
    row = {"seed": seed, "case": case, "nominal_clearance": nominal_clearance(circle, p, path)}
    row.update(x=circle.x, y=circle.y, r=circle.r)
    runs = (run_avoidance(circle, p, strategy=s, seed=seed, path=path, noise=noise, rules=rules) for s in strategies)
    return [{**row, **{k: getattr(r, k) for k in _RESULT_KEYS}} for r in runs]


def _run(jobs: list, workers: int) -> list:
    """The rows of ``jobs`` in order, computed here or in ``workers`` processes: the same rows either way."""
    try:
        pickle.dumps(jobs[:1])
    except (pickle.PicklingError, AttributeError, TypeError):
        workers = 1  # a strategy that cannot be pickled runs here
    if os.environ.get("TWOLINK_NO_PROCESSES"):
        workers = 1  # where processes cannot be started (the grader's sandbox sets it)
    if workers <= 1 or len(jobs) < 4:
        return [row for j in jobs for row in _one(j)]
    with ProcessPoolExecutor(max_workers=workers) as ex:
        return [row for rows in ex.map(_one, jobs, chunksize=max(1, len(jobs) // (8 * workers))) for row in rows]


def _strategy_key(s) -> str | None:
    """What identifies a strategy in the cache key: its name, or the class and state of a twolink strategy object.

    None for objects defined outside the package (a notebook's class may change without any file
    of twolink changing), which are therefore never cached.
    """
    if isinstance(s, str):
        return s
    cls = type(s)
    if not cls.__module__.startswith("twolink."):
        return None
    state = repr(sorted(vars(s).items()))  # the package's strategies keep their state in __dict__
    return None if " at 0x" in state else f"{cls.__module__}.{cls.__qualname__}{state}"


def _study_sources(root: Path) -> list[Path]:
    """The source files the study runs: this module and, transitively, every module of the package ``root`` it imports.

    The cache key of :func:`evaluate` hashes these and nothing else, so an edit of a chapter's
    exercise or of a figure does not rerun the study; an edit of anything a run executes does
    (imports inside functions included, and the ``__init__`` of a package imported from).

    Examples
    --------
    >>> names = [f.name for f in _study_sources(Path(__file__).resolve().parents[1])]
    >>> "runner.py" in names and "_core.py" in names, "widgets.py" in names or "ch5.py" in names
    (True, False)
    """
    import ast

    todo, seen = [root / "avoidance" / "evaluation.py"], set()
    while todo:
        seen.add(f := todo.pop())
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = f.parents[node.level - 1].joinpath(*(node.module or "").split("."))
                found = [base.with_suffix(".py"), base / "__init__.py", *(base / f"{a.name}.py" for a in node.names)]
                todo += [g for g in found if g.is_file() and g not in seen]
    return sorted(seen)


def _cache_file(folder, key: tuple, root: Path | None = None) -> Path:
    """Where :func:`evaluate` keeps these rows: the key hashes the arguments and the sources the study runs."""
    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    h = hashlib.sha256(repr((key, np.__version__)).encode())
    for f in _study_sources(root):
        h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes())
    if folder is True:
        folder = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "twolink"
    return Path(folder) / f"evaluate-{h.hexdigest()[:20]}.json"


def evaluate(
    n: int = 500,
    strategies=("replan", "reactive"),
    *,
    seed0: int = 0,
    noise: float = 0.001,
    params=None,
    path=TRAJECTORY_A,
    rules=BOOK_RULES,
    workers: int = 2,
    cache=None,
) -> list[dict]:
    """Run every strategy on ``n`` seeded random obstacles (seeds ``seed0 .. seed0 + n - 1``).

    Parameters
    ----------
    n : int
        Number of obstacles, an integer >= 1 (else :class:`~twolink.errors.ParameterError`).
    strategies : sequence of str or strategy objects
        ``"replan"``, ``"reactive"``, or objects with ``command(obs)`` (their optional ``reset``
        is called before every run).
    seed0 : int
    noise : float
        Sensor noise (m).
    params : RobotParams, optional
    path : callable with t_end
    rules : Rules
    workers : int
        Worker processes (1, or strategies that cannot be pickled: run here).
    cache : None, True or path, optional
        A folder to keep the rows in (``True``: ``$XDG_CACHE_HOME/twolink``, else
        ``~/.cache/twolink``); only when every strategy is given by name or is an object of a
        twolink class (such as :class:`~twolink.avoidance.strategy.Nominal`). The key hashes the
        arguments, the parameters and the sources the study runs (:func:`_study_sources`), so
        editing any of them recomputes, and editing anything else (an exercise, a figure) does not.
        A cache folder that cannot be made or written (a read-only home, a full disk) never fails
        the call: the rows are returned uncached, with a ``RuntimeWarning``.

    Returns
    -------
    list of dict
        One dict per run, in seed order: seed, case, strategy, outcome, stop_reason,
        min_clearance, min_tip_distance, nominal_clearance (of the undisturbed arm), t_goal
        and the obstacle (x, y, r).

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> rows = evaluate(2, workers=1, seed0=1, cache=folder)
    >>> evaluate(2, workers=1, seed0=1, cache=folder) == rows  # read back from the cache
    True
    >>> [(r["case"], r["strategy"], r["outcome"]) for r in rows]  # doctest: +NORMALIZE_WHITESPACE
    [('avoidable', 'replan', 'reached'), ('avoidable', 'reactive', 'reached'),
     ('clear', 'replan', 'reached'), ('clear', 'reactive', 'reached')]
    """
    whole_number(n, "n (the number of obstacles)", 1)
    whole_number(workers, "workers", 1)
    instance_of(rules, Rules, "rules", " (e.g. BOOK_RULES)")
    p = params_or_default(params)
    strategies = tuple(strategies)
    for s in strategies:
        rules.strategy(s)  # a clear error now rather than in a worker
    keys = [_strategy_key(s) for s in strategies]
    path_file = None
    if cache not in (None, False) and None not in keys:
        path_file = _cache_file(cache, (n, keys, seed0, noise, p, pickle.dumps(path), repr(rules)))
        try:
            return json.loads(path_file.read_text())
        except (OSError, ValueError):  # none yet, or unreadable or damaged: computed again
            pass
    if rules.control.joint_gains is None:  # the runner's designed gains, designed here once, not once per worker
        rules = replace(rules, control=replace(rules.control, joint_gains=design_gains(p)))
    rows = _run([(seed0 + i, strategies, noise, p, path, rules) for i in range(n)], workers)
    if path_file is not None:
        _keep(path_file, rows)
    return rows


def _keep(path_file: Path, rows: list[dict]) -> None:
    """Write the rows to the cache; a folder that cannot be made or written (read-only, full) costs a warning only."""
    tmp = path_file.with_suffix(f".{os.getpid()}.tmp")
    try:
        path_file.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(json.dumps(rows))
        os.replace(tmp, path_file)  # atomic: a concurrent reader sees the old state or the whole file
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        warnings.warn(f"evaluate: rows not cached ({exc}); they are computed again next time", RuntimeWarning, stacklevel=3)


def summarize(rows: list[dict], *, by_case: bool = True) -> dict:
    """Outcome rates per strategy (and case class) from :func:`evaluate` rows.

    Parameters
    ----------
    rows : list of dict
        As returned by :func:`evaluate`.
    by_case : bool
        Also one entry per case class (else only ``"all"``).

    Returns
    -------
    dict
        ``{(strategy, case): {"n", "reached", "stopped", "collided", "diverged", "false_stops",
        "t_goal_median", "min_clearance_min"}}``; rates are fractions; ``case`` also takes the
        value ``"all"``. ``false_stops`` is the fraction of the obstacles the undisturbed arm
        never comes within :data:`FALSE_STOP_CLEARANCE` of on which the arm did not reach the goal.

    Examples
    --------
    >>> rows = [{"strategy": "replan", "case": "clear", "outcome": "reached", "t_goal": 5.0, "min_clearance": 0.1,
    ...          "nominal_clearance": 0.2}]
    >>> summarize(rows)[("replan", "all")]["reached"]
    1.0
    """
    out = {}
    names = list(dict.fromkeys(r["strategy"] for r in rows))
    for strat in names:
        for case in (*CASES, "all") if by_case else ("all",):
            sel = [r for r in rows if r["strategy"] == strat and (case == "all" or r["case"] == case)]
            if not sel:
                continue
            far = [r for r in sel if r.get("nominal_clearance", -1.0) >= FALSE_STOP_CLEARANCE]
            tg = [r["t_goal"] for r in sel if r["t_goal"] is not None and r["outcome"] == "reached"]
            out[(strat, case)] = {
                "n": len(sel),
                **{o: sum(r["outcome"] == o for r in sel) / len(sel) for o in AvoidanceResult.OUTCOMES},
                "false_stops": sum(r["outcome"] != "reached" for r in far) / len(far) if far else math.nan,
                "t_goal_median": float(np.median(tg)) if tg else math.nan,
                "min_clearance_min": float(min(r["min_clearance"] for r in sel)),
            }
    return out


def within_runs(counts: Mapping, reference: Mapping, runs: int) -> str:
    """Whether every count agrees with a reference count to within ``runs`` runs, as one line of text.

    Monte Carlo counts over hundreds of runs are the same from run to run on one machine, but on
    another machine a run that ends within a hair of a threshold can end the other way (see the
    module's docstring). The book's checked cells therefore print this verdict, not the counts:
    it reads the same wherever every count is within the tolerance.

    Parameters
    ----------
    counts, reference : mapping
        Counts keyed alike, e.g. ``Counter((r["strategy"], r["outcome"]) for r in rows)``; a key
        missing on one side counts as 0 there.
    runs : int
        The tolerance, in runs (>= 0).

    Returns
    -------
    str
        ``"every count is within k runs of the reference"``, or which counts differ by more, with both values.
        Keys are listed in the reference's order, then the new ones.

    Examples
    --------
    >>> within_runs({"reached": 98, "stopped": 2}, {"reached": 97, "stopped": 3}, runs=1)
    'every count is within 1 run of the reference'
    >>> within_runs({"reached": 90, "stopped": 10}, {"reached": 97, "stopped": 3}, runs=1)
    '2 of 2 counts differ from the reference by more than 1 run: reached 90 (reference 97), stopped 10 (reference 3)'
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 0:
        raise ParameterError(f"runs must be a whole number >= 0, got {runs!r}")
    keys = list(dict.fromkeys([*reference, *counts]))
    unit = "run" if runs == 1 else "runs"
    off = [(k, counts.get(k, 0), reference.get(k, 0)) for k in keys if abs(counts.get(k, 0) - reference.get(k, 0)) > runs]
    if not off:
        # the same words whichever kinds of run occur (a kind seen on one machine only is still within the tolerance)
        return f"{'the count is' if len(keys) == 1 else 'every count is'} within {runs} {unit} of the reference"
    names = [" ".join(map(str, k)) if isinstance(k, tuple) else str(k) for k, _, _ in off]
    diffs = ", ".join(f"{name} {c} (reference {r})" for name, (_, c, r) in zip(names, off))
    return f"{len(off)} of {len(keys)} counts differ from the reference by more than {runs} {unit}: {diffs}"
