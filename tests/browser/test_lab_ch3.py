"""Chapter 3 in a real JupyterLab, driven by headless Chromium.

Opens Chapter 3 over a temporary copy of the notebooks (the shared ``lab_server``), runs the slider's
cell and the cells it needs (``slider_notebook``), moves the polar-angle slider of the IK explorer with
the keyboard and drags it with the mouse (``check_live_slider``): the figure must follow the drag, and
the printed poses of both branches must be those :func:`twolink.kinematics.ik_trajectory` gives here
for the slider's target.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.browser.conftest import check_live_slider, open_slider

NOTEBOOK = "03_task_space_trajectories.ipynb"
MARKER = "def target_view()"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def expected_report(theta_deg: float, r: float) -> list[str]:
    """The pose strings the chapter prints for this target, computed independently here."""
    from twolink import RobotParams
    from twolink.kinematics import ik_trajectory

    p = RobotParams()
    x, y = r * np.cos(np.radians(theta_deg)), r * np.sin(np.radians(theta_deg))
    out = []
    for elbow in ("down", "up"):
        q, ok = ik_trajectory(x, y, p, elbow)
        q = np.degrees(q)
        out.append(f"{elbow}: q = ({q[0]:.1f}°, {q[1]:.1f}°) {'ok' if ok else 'violates limits / out of reach'}")
    return out


def test_ik_slider_recomputes_while_dragged_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, _ = open_slider(page, lab, NOTEBOOK, MARKER, "theta_deg", image_timeout=120_000)
        check = check_live_slider(page, box, lambda v: expected_report(v[0], v[1]))
        assert max(check.key_latencies) < 10.0, f"{NOTEBOOK}: {check.summary()}"
    finally:
        page.close()
