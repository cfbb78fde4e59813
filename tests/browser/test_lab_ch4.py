"""Chapter 4 in a real JupyterLab, driven by headless Chromium.

Starts ``jupyter lab`` from this interpreter on a free loopback port over a temporary copy of
the notebooks (the shared ``lab_server``), opens Chapter 4, runs the slider's
cell and the cells it needs (``slider_notebook``), moves the
task-gain slider ``Kp`` with the keyboard and checks that the figure and the printed tracking
metrics change and agree with :func:`twolink.taskspace.run_task_space` computed here for the
sliders' new values, within a few seconds even on a busy machine.
"""

from __future__ import annotations

import time

import pytest

from tests.browser.conftest import open_slider

NOTEBOOK = "04_task_space_pi.ipynb"
MARKER = "def run_for(Kp, Ki)"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def expected_summary(Kp: float, Ki: float) -> str:
    from twolink.control import REPORT_GAINS_MODEL_FREE, JointPID
    from twolink.taskspace import TaskPIGains, run_task_space
    from twolink.trajectory import TRAJECTORY_A

    inner = JointPID(REPORT_GAINS_MODEL_FREE, gravity_compensation=False)
    return run_task_space(TRAJECTORY_A, inner, TaskPIGains(Kp=(Kp, 0.5 * Kp), Ki=(Ki, 0.5 * Ki))).metrics().summary()


def test_task_gain_slider_resimulates_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, img = open_slider(page, lab, NOTEBOOK, MARKER, "Kp")
        readouts = box.locator(".widget-readout")
        kp0, ki0 = float(readouts.nth(0).text_content()), float(readouts.nth(1).text_content())
        text0 = box.text_content()
        src0 = img.get_attribute("src")
        assert expected_summary(kp0, ki0) in text0

        handle = box.locator(".widget-slider .noUi-handle").first
        handle.focus()
        t0 = time.time()
        handle.press("ArrowRight")  # one step (0.5/s): one re-simulation and redraw
        deadline = time.time() + 60
        kp = kp0
        while time.time() < deadline:
            kp = float(readouts.nth(0).text_content())
            if kp != kp0 and expected_summary(kp, ki0) in box.text_content():
                break
            time.sleep(0.1)
        elapsed = time.time() - t0
        assert kp > kp0, "the slider did not move"
        text = box.text_content()
        expected = expected_summary(kp, ki0)
        assert expected in text, f"printed metrics {text!r} do not match Kp = {kp}: {expected!r}"
        assert text != text0
        src = img.get_attribute("src")
        assert src and src != src0, "the figure was not redrawn"
        # the redraw (simulation, figure, transfer) comes back quickly. The bound is generous: it must hold on a
        # shared 2-core machine at load 10, where one redraw measured 4.7 s end to end (0.7 s in the kernel)
        assert elapsed < 10.0, f"the redraw took {elapsed:.1f} s"
    finally:
        page.close()
