"""Chapter 5 in a real JupyterLab, driven by headless Chromium: move the obstacle with a slider.

Uses the shared JupyterLab server fixture (a copy of the notebooks, no token). Opens Chapter 5,
runs the slider's cell and the cells it needs (``slider_notebook``), moves the obstacle's x slider
with the keyboard and drags it with the mouse (``check_live_slider``): the arm's run is simulated
again while the slider moves, and the printed outcome must be the one
:func:`twolink.avoidance.run_avoidance` gives here for the sliders' values.
"""

from __future__ import annotations

import pytest

from tests.browser.conftest import check_live_slider, open_slider

NOTEBOOK = "05_obstacle_avoidance.ipynb"
MARKER = "def run_view()"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def _expected(x: float, y: float, r: float) -> str:
    from twolink.avoidance import Circle, run_avoidance

    res = run_avoidance(Circle(x, y, r), noise=0.001, seed=0)
    return f"{res.outcome} {res.stop_reason or ''}".strip()


def test_obstacle_slider_resimulates_while_dragged_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, _ = open_slider(page, lab, NOTEBOOK, MARKER, "x")
        check = check_live_slider(page, box, lambda v: [_expected(*v)])
        assert max(check.key_latencies) < 10.0, f"{NOTEBOOK}: {check.summary()}"
    finally:
        page.close()
