"""Speed of the chapters' live sliders: one move of each, in the kernel, as the reader waits for it.

A move is what happens in the kernel between the browser's new slider value and the image it gets
back: the chapter's simulation, the update of the figure and the PNG (``twolink.widgets.explore``:
one figure per slider, only the changed artists drawn again, by blitting). Each slider cell of
``notebooks/`` runs here with the cells it needs (:func:`tests.nbdeps.needed_cells`), outside a
kernel; a move is one assignment to its slider's value (the callback runs synchronously).

Baseline, measured in the same run: the way the sliders worked before, a new figure per move
(the static frame's ``view()`` and ``update``) rendered to PNG as the inline backend does it
(``print_figure`` with ``bbox_inches="tight"``). Target: a move within 100 ms on the reference
2-core machine. The ``machine`` line times the compiled 5 s joint-PID run of ``bench_pid``
(about 1 ms there, NOTES.md section 7): divide a move by that factor to compare across machines.
Each slider's lines also split a move into the chapter's ``update`` (simulation and artist
changes) and the drawing, and give what a full redraw of the same kept figure would cost.

Run ``python benchmarks/bench_sliders.py [--quick]`` or all benchmarks with ``python benchmarks/run.py``.
"""

from __future__ import annotations

import ast
import contextlib
import io
import json
import statistics
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from run import best_time, report  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
REFERENCE_PID_5S = 1e-3  # s, the compiled 5 s joint-PID run on the reference 2-core machine (NOTES.md section 7)
TARGET_MS = 100.0  # per move on the reference machine

# chapter, a string of its slider cell, the slider moved (the others stay at their start)
SLIDERS = [
    ("01_equations_of_motion.ipynb", "def drift_view()", "dL1_mm"),
    ("02_joint_pid.ipynb", '"Kp1": [100', "Kp1"),
    ("02_joint_pid.ipynb", '"Kp2": [10', "Kp2"),
    ("02_joint_pid.ipynb", "def hold_view()", "hold_ms"),
    ("03_task_space_trajectories.ipynb", "def target_view()", "theta_deg"),
    ("04_task_space_pi.ipynb", "def gains_view()", "Kp"),
    ("05_obstacle_avoidance.ipynb", "def run_view()", "x"),
]


def slider_cell(notebook: str, marker: str):
    """Run the slider cell containing ``marker`` and what it needs; return ``(ui, explore's arguments)``."""
    import twolink.widgets as widgets
    from tests.nbdeps import needed_cells

    nb = json.loads((ROOT / "notebooks" / notebook).read_text())
    code = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"]
    (hit,) = [i for i, src in enumerate(code) if marker in src]
    calls = []
    real = widgets.explore

    def spy(view, grid, **kw):  # the ui as the chapter builds it, and what it was built from
        calls.append((view, grid, kw))
        return real(view, grid, **kw)

    ns: dict = {}
    widgets.explore = spy  # the cells call widgets.explore or import it after this
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            for i in needed_cells(code[: hit + 1], [hit]):
                tree = ast.parse("\n".join("" if s.lstrip().startswith(("%", "!")) else s for s in code[i].splitlines()))
                last = tree.body.pop() if i == hit else None  # the explore(...) the cell displays
                exec(compile(tree, notebook, "exec"), ns)
        ui = eval(compile(ast.Expression(last.value), notebook, "eval"), ns)
    finally:
        widgets.explore = real
    plt.close("all")
    return ui, calls[-1]


def slider(ui, name: str):
    (s,) = [c for c in ui.children if getattr(c, "description", None) == name]
    return s


def moves(s, n: int) -> list[float]:
    """Move ``s`` ``n`` steps to the right (from its minimum again at its maximum); seconds per move."""
    out = []
    for _ in range(n):
        v = s.value + s.step if s.value + s.step <= s.max else s.min
        t0 = time.perf_counter()
        s.value = v
        out.append(time.perf_counter() - t0)
    return out


def old_move(view, values: dict) -> None:
    """The baseline: a new figure for the move, rendered to PNG as the inline backend displays it."""
    from IPython.core.pylabtools import print_figure

    from twolink.widgets import _still

    fig, update = view()
    _still(fig, update, values)
    print_figure(fig, "png", bbox_inches="tight")
    plt.close(fig)


def update_share(view, grid: dict, kw: dict, name: str, n: int) -> tuple[float, float]:
    """The chapter's ``update`` alone (simulation and artist changes): median over ``n`` moves of ``name`` (s).

    Also returns what a full redraw of the same kept figure and its PNG cost (best of 3; what
    ipympl, matplotlib's widget backend, does on each ``draw_idle``), for comparison with blitting.
    """
    from twolink.widgets import _Live

    live = _Live(view, max(kw.get("dpi", 80), 80))
    spent = []
    update = live.update

    def timed(**values):
        t0 = time.perf_counter()
        out = update(**values)
        spent.append(time.perf_counter() - t0)
        return out

    live.update = timed
    values = {k: float(v[0]) for k, v in grid.items()}
    lo, hi, step = (kw.get("live_ranges") or {}).get(name, (min(grid[name]), max(grid[name]), None))
    step = step or (hi - lo) / 100
    values[name] = hi  # down from the top: values the moves did not visit (the chapters cache their runs)
    for _ in range(n + 2):
        live.render(values)
        values[name] -= step
    for a in live.fig.findobj(lambda a: a.get_animated()):
        a.set_animated(False)

    def full() -> None:
        from PIL import Image

        live.canvas.draw()
        Image.fromarray(np.asarray(live.canvas.buffer_rgba())).save(io.BytesIO(), format="png")

    redraw = best_time(full, 3)
    plt.close(live.fig)
    return statistics.median(spent[2:]), redraw


def machine_factor(repeat: int) -> float:
    """This machine's compiled 5 s joint PID run (``bench_pid``'s) over the reference machine's (NOTES.md section 7)."""
    from bench_pid import compiled_pid_5s

    return best_time(compiled_pid_5s, repeat) / REFERENCE_PID_5S


def main(quick: bool = False) -> dict:
    n = 5 if quick else 21
    out = {}
    for notebook, marker, name in SLIDERS:
        ui, (view, grid, kw) = slider_cell(notebook, marker)
        s = slider(ui, name)
        moves(s, 2)  # warm-up: caches, compiled kernels
        factor = machine_factor(20)  # just before the moves: a shared machine's load changes by the minute
        t = statistics.median(moves(s, n))
        values = {c.description: c.value for c in ui.children if hasattr(c, "step")}
        base = best_time(lambda view=view, values=values: old_move(view, values), 1 if quick else 3)
        key = f"{notebook[:2]}_{name}"
        out[key] = report(f"{key} one move (baseline: a new figure per move, inline PNG)", t, base)
        own, redraw = update_share(view, grid, kw, name, n)
        scaled = t * 1e3 / factor
        out[key].update(machine_factor=factor, reference_machine_ms=scaled, update_time=own, full_redraw_time=redraw)
        print(
            f"  of which the chapter's update (simulation, artists) {own * 1e3:.1f} ms, drawing and PNG {(t - own) * 1e3:.1f} ms "
            f"(a full redraw of the kept figure and its PNG, as ipympl draws: {redraw * 1e3:.1f} ms)"
        )
        print(
            f"  machine factor {factor:.2f} (compiled 5 s PID run {factor * REFERENCE_PID_5S * 1e3:.2f} ms here, 1 ms on the "
            f"reference machine): {scaled:.0f} ms there; target < {TARGET_MS:g} ms: {'met' if scaled < TARGET_MS else 'NOT met'}"
        )
        plt.close("all")
    return out


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
