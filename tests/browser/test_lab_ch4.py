"""Chapter 4 in a real JupyterLab, driven by headless Chromium.

Starts ``jupyter lab`` from this interpreter on a free loopback port over a temporary copy of
the notebooks (the shared ``lab_server``), opens Chapter 4, runs the slider's cell and the cells
it needs (``slider_notebook``), moves the task-gain slider ``Kp`` with the keyboard and drags it
with the mouse (``check_live_slider``): the figure must follow the drag, and the printed tracking
metrics must agree with :func:`twolink.taskspace.run_task_space` computed here for the sliders' values.
"""

from __future__ import annotations

import pytest

from tests.browser.conftest import check_live_slider, open_slider

NOTEBOOK = "04_task_space_pi.ipynb"
MARKER = "def gains_view()"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def expected_summary(Kp: float, Ki: float) -> str:
    from twolink.gains import REPORT_GAINS_MODEL_FREE, JointPID, TaskPIGains
    from twolink.taskspace import run_task_space
    from twolink.trajectory import TRAJECTORY_A

    inner = JointPID(REPORT_GAINS_MODEL_FREE, gravity_compensation=False)
    return run_task_space(TRAJECTORY_A, inner, TaskPIGains(Kp=(Kp, 0.5 * Kp), Ki=(Ki, 0.5 * Ki))).metrics().summary()


def test_task_gain_slider_resimulates_while_dragged_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, _ = open_slider(page, lab, NOTEBOOK, MARKER, "Kp")
        check = check_live_slider(page, box, lambda v: [expected_summary(v[0], v[1])])
        # generous: it must hold on a shared 2-core machine at load 10
        assert max(check.key_latencies) < 10.0, f"{NOTEBOOK}: {check.summary()}"
    finally:
        page.close()
