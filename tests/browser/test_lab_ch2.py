"""Chapter 2 in a real JupyterLab, driven by headless Chromium.

Starts ``jupyter lab`` from this interpreter on a free loopback port (no token, no browser,
news pop-up off) over a temporary copy of the notebooks, opens Chapter 2, runs the slider's
cell and the cells it needs (``slider_notebook``), moves the Kp slider with the keyboard and
drags it with the mouse (``check_live_slider``): the figure must change while the slider is
dragged, and the printed step metrics must agree with :func:`twolink.batch.step_summary`
computed here for the slider's new value.
"""

from __future__ import annotations

import pytest

from tests.browser.conftest import check_live_slider, open_slider

NOTEBOOK = "02_joint_pid.ipynb"
MARKER = '"Kp1": [100'  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def test_kp_slider_resimulates_while_dragged_in_jupyterlab(browser, lab):
    from twolink.batch import step_summary

    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, _ = open_slider(page, lab, NOTEBOOK, MARKER, "Kp1")
        check = check_live_slider(page, box, lambda v: [step_summary(v[0], joint=1)])
        assert max(check.key_latencies) < 5.0, f"{NOTEBOOK}: {check.summary()}"
    finally:
        page.close()
