"""Chapter 2 in a real JupyterLab, driven by headless Chromium.

Starts ``jupyter lab`` from this interpreter on a free loopback port (no token, no browser,
news pop-up off) over a temporary copy of the notebooks, opens Chapter 2, runs the slider's
cell and the cells it needs (``slider_notebook``), moves
the Kp slider with the keyboard and checks that the figure and the printed step metrics change
and agree with :func:`twolink.batch.step_summary` computed here for the slider's new value.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from tests.browser.conftest import open_slider

ROOT = Path(__file__).resolve().parents[2]

NOTEBOOK = "02_joint_pid.ipynb"
MARKER = '"Kp1": [100'  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def test_kp_slider_resimulates_in_jupyterlab(browser, lab):
    from twolink.batch import step_summary

    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, img = open_slider(page, lab, NOTEBOOK, MARKER, "Kp1")
        out = box  # the interact's text: slider label, readout and the printed metrics
        text0 = out.text_content()
        src0 = img.get_attribute("src")
        value0 = float(box.locator(".widget-readout").first.text_content())
        assert step_summary(value0, joint=1) in text0

        handle = box.locator(".widget-slider .noUi-handle").first
        handle.focus()
        for _ in range(3):
            handle.press("ArrowRight")
        deadline = time.time() + 60
        value = value0
        while time.time() < deadline:
            value = float(box.locator(".widget-readout").first.text_content())
            text = out.text_content()
            if value != value0 and step_summary(value, joint=1) in text:
                break
            time.sleep(0.3)
        assert value > value0, "the slider did not move"
        text = out.text_content()
        expected = step_summary(value, joint=1)
        assert expected in text, f"printed metrics {text!r} do not match Kp1 = {value}: {expected!r}"
        assert text != text0
        src = img.get_attribute("src")
        assert src and src != src0, "the figure was not redrawn"
    finally:
        page.close()
