"""Chapter 1's mismatch slider in a real JupyterLab, driven by headless Chromium.

Opens Chapter 1 in JupyterLab (the shared ``lab_server``), runs the slider's cell and the cells
it needs (``slider_notebook``), moves the ``dL1_mm`` slider with the keyboard and drags it with the
mouse (``check_live_slider``): the figure must follow the drag, and the printed summary must match
a run of Task 1c computed here for the slider's value.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from tests.browser.conftest import check_live_slider, open_slider

NOTEBOOK = "01_equations_of_motion.ipynb"
MARKER = "def drift_view()"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def expected_summary(dL1_mm: float) -> str:
    """What the notebook prints under the figure for ``dL1_mm``: Task 1c re-run here."""
    import numpy as np

    from twolink import RobotParams, dynamics
    from twolink.gains import gravity_compensation
    from twolink.sim import simulate

    p = RobotParams()
    plant = replace(p, L1=p.L1 + dL1_mm / 1e3)
    res = simulate((0.0, 0.0), 5.0, controller=gravity_compensation(p), params=p, plant=plant)
    tau_e = dynamics.gravity([0.0, 0.0], p) - dynamics.gravity([0.0, 0.0], plant)
    q1, q2 = np.degrees(res.q[-1])
    return (
        f"ΔL1 = {dL1_mm:g} mm: leftover torque on joint 1 {tau_e[0]:+.4f} N m; "
        f"after {res.t[-1]:g} s q1 = {q1:+.2f} deg, q2 = {q2:+.2f} deg"
    )


def test_mismatch_slider_resimulates_while_dragged_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, _ = open_slider(page, lab, NOTEBOOK, MARKER, "dL1_mm")
        check = check_live_slider(page, box, lambda v: [expected_summary(v[0])])
        assert max(check.key_latencies) < 5.0, f"{NOTEBOOK}: {check.summary()}"
    finally:
        page.close()
