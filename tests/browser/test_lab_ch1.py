"""Chapter 1's mismatch slider in a real JupyterLab, driven by headless Chromium.

Opens Chapter 1 in JupyterLab (the shared ``lab_server``), runs the slider's
cell and the cells it needs (``slider_notebook``), moves
the ``dL1_mm`` slider with the keyboard and checks that the figure is redrawn and that the
printed summary matches a run of Task 1c computed here for the slider's new value.
"""

from __future__ import annotations

import time
from dataclasses import replace

import pytest

from tests.browser.conftest import open_slider

NOTEBOOK = "01_equations_of_motion.ipynb"
MARKER = "def draw_drift(dL1_mm)"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def expected_summary(dL1_mm: float) -> str:
    """What the notebook prints under the figure for ``dL1_mm``: Task 1c re-run here."""
    from twolink import RobotParams, dynamics, plotting
    from twolink.control import gravity_compensation
    from twolink.sim import simulate

    p = RobotParams()
    plant = replace(p, L1=p.L1 + dL1_mm / 1e3)
    res = simulate((0.0, 0.0), 5.0, controller=gravity_compensation(p), params=p, plant=plant)
    tau_e = dynamics.gravity([0.0, 0.0], p) - dynamics.gravity([0.0, 0.0], plant)
    return plotting.drift_summary(dL1_mm, res, tau_e[0])


def _number(readout) -> float:
    """The slider's readout as a float (ipywidgets writes negative numbers with a Unicode minus)."""
    return float(readout.text_content().replace("\u2212", "-"))


def _wait_for(box, readout, value0, timeout=60.0):
    """Wait until the readout differs from ``value0`` and the printed summary matches it; return (value, seconds)."""
    start = time.time()
    value = value0
    while time.time() - start < timeout:
        value = _number(readout)
        if value != value0 and expected_summary(value) in (box.text_content() or ""):
            break
        time.sleep(0.05)
    return value, time.time() - start


def test_mismatch_slider_resimulates_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, img = open_slider(page, lab, NOTEBOOK, MARKER, "dL1_mm")
        readout = box.locator(".widget-readout").first
        value0 = _number(readout)
        text0, src0 = box.text_content(), img.get_attribute("src")
        assert expected_summary(value0) in text0

        handle = box.locator(".widget-slider .noUi-handle").first
        handle.focus()
        handle.press("ArrowRight")
        value1, seconds = _wait_for(box, readout, value0)
        assert value1 > value0, "the slider did not move"
        assert expected_summary(value1) in box.text_content(), f"summary does not match dL1_mm = {value1}"
        assert seconds < 5.0, f"one redraw took {seconds:.2f} s in the browser"
        for _ in range(2):
            handle.press("ArrowRight")
        value, _ = _wait_for(box, readout, value1)
        text = box.text_content()
        expected = expected_summary(value)
        assert value > value1 and expected in text, f"printed {text!r} does not match dL1_mm = {value}: {expected!r}"
        assert text != text0
        src = img.get_attribute("src")
        assert src and src != src0, "the figure was not redrawn"
    finally:
        page.close()
