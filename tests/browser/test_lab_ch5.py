"""Chapter 5 in a real JupyterLab, driven by headless Chromium: move the obstacle with a slider.

Uses the shared JupyterLab server fixture (a copy of the notebooks, no token). Opens
Chapter 5, runs the slider's
cell and the cells it needs (``slider_notebook``), moves the obstacle's x slider with the keyboard and checks that the arm's
run is simulated again: the figure changes and the printed outcome is the one
:func:`twolink.avoidance.run_avoidance` gives here for the slider's new values.
"""

from __future__ import annotations

import time

import pytest

from tests.browser.conftest import open_slider

NOTEBOOK = "05_obstacle_avoidance.ipynb"
MARKER = "def draw_run(x, y, r)"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def _expected(x: float, y: float, r: float) -> str:
    from twolink.avoidance import Circle, run_avoidance

    res = run_avoidance(Circle(x, y, r), noise=0.001, seed=0)
    return f"{res.outcome} {res.stop_reason or ''}".strip()


def test_obstacle_slider_resimulates_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, img = open_slider(page, lab, NOTEBOOK, MARKER, "x")
        readouts = box.locator(".widget-readout")
        values0 = [float(readouts.nth(i).text_content()) for i in range(3)]
        src0 = img.get_attribute("src")
        assert _expected(*values0) in box.text_content()

        handle = box.locator(".widget-slider .noUi-handle").first
        handle.focus()
        for _ in range(5):
            handle.press("ArrowRight")
        deadline, values = time.time() + 90, values0
        while time.time() < deadline:
            values = [float(readouts.nth(i).text_content()) for i in range(3)]
            src = img.get_attribute("src")
            if values[0] != values0[0] and src != src0:
                break
            time.sleep(0.3)
        assert values[0] > values0[0], "the slider did not move"
        assert img.get_attribute("src") != src0, "the figure was not redrawn"
        expected = _expected(*values)
        deadline = time.time() + 30
        while expected not in box.text_content() and time.time() < deadline:
            time.sleep(0.3)
        assert expected in box.text_content(), f"printed {box.text_content()!r}, expected {expected!r} for {values}"
    finally:
        page.close()
