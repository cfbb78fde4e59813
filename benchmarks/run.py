"""Speed benchmarks: every number is a ratio against a baseline measured in the same run.

Usage: ``python benchmarks/run.py [--quick]`` (``make bench``). Each ``bench_*.py`` module in
this folder has a ``main(quick: bool) -> dict`` that prints its lines and returns its numbers.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))


def best_time(fn, repeat: int) -> float:
    """Best wall time of ``repeat`` calls (s), after one warm-up call."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def report(name: str, t: float, baseline: float, target: float | None = None) -> dict:
    ratio = baseline / t
    goal = "" if target is None else f"  target >= {target:g}x: {'met' if ratio >= target else 'NOT met'}"
    print(f"{name}: {t * 1e3:.3f} ms (baseline {baseline * 1e3:.1f} ms) ratio {ratio:.0f}x{goal}")
    return {"time": t, "baseline": baseline, "ratio": ratio}


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    args = ap.parse_args(argv)
    results = {}
    for path in sorted(HERE.glob("bench_*.py")):
        mod = importlib.import_module(path.stem)
        print(f"== {path.stem}")
        results[path.stem] = mod.main(quick=args.quick)
    build_report()
    return 0


def build_report(path: Path = HERE.parent / "_build" / "build-report.json") -> dict | None:
    """Print the last book build's times and sizes (written by ``tools/build_book.py``)."""
    import json

    print("== book build (last `make book`)")
    if not path.exists():
        print("no build report: run `make book` first")
        return None
    rep = json.loads(path.read_text())
    limits = rep.get("limits_bytes", {})
    print(f"build {rep['build_wall_seconds']:.0f} s wall, of which executing notebooks {rep['execution_wall_seconds']:.0f} s")
    for name, seconds in sorted((rep.get("last_execution_seconds") or rep.get("executed_seconds", {})).items()):
        print(f"  {name}: {seconds:.1f} s (last execution{'' if name in rep.get('executed_seconds', {}) else ', cached since'})")
    print(f"site {rep['site_bytes'] / 1e6:.1f} MB (limit {limits.get('site', 0) / 1e6:.0f} MB)")
    for page, size in list(rep.get("heaviest_pages_bytes", {}).items())[:5]:
        print(f"  {page}: {size / 1e6:.2f} MB (limit {limits.get('page', 0) / 1e6:.0f} MB)")
    return rep


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
