"""Chapter 3 in a real JupyterLab, driven by headless Chromium.

Opens Chapter 3 over a temporary copy of the notebooks (the shared ``lab_server``), runs the slider's
cell and the cells it needs (``slider_notebook``), moves the polar-angle slider of the IK explorer with the keyboard and checks
that the figure is redrawn and that the printed poses of both branches are those
:func:`twolink.kinematics.ik_trajectory` gives here for the slider's new target.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from tests.browser.conftest import open_slider

NOTEBOOK = "03_task_space_trajectories.ipynb"
MARKER = "def target_report(theta_deg"  # the slider's cell (it and what it needs run)
pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("jupyterlab")]


def expected_report(theta_deg: float, r: float) -> list[str]:
    """The pose strings the chapter's ``target_report`` prints for this target, computed independently here."""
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


def _readouts(box) -> tuple[float, float]:
    values = [float(v.replace("\u2212", "-")) for v in box.locator(".widget-readout").all_text_contents()]
    return values[0], values[1]


def test_ik_slider_recomputes_in_jupyterlab(browser, lab):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        box, img = open_slider(page, lab, NOTEBOOK, MARKER, "theta_deg", image_timeout=120_000)
        theta0, r0 = _readouts(box)
        for line in expected_report(theta0, r0):
            assert line in box.text_content()
        src0 = img.get_attribute("src")

        handle = box.locator(".widget-slider .noUi-handle").first
        handle.focus()
        t_press = time.time()
        for _ in range(5):
            handle.press("ArrowRight")
        deadline = time.time() + 60
        theta = theta0
        while time.time() < deadline:
            theta, r = _readouts(box)
            text = box.text_content()
            if theta != theta0 and all(line in text for line in expected_report(theta, r)):
                break
            time.sleep(0.1)
        elapsed = time.time() - t_press
        assert theta > theta0, "the slider did not move"
        text = box.text_content()
        for line in expected_report(theta, r):
            assert line in text, f"printed poses {text!r} do not match theta = {theta} deg: {line!r}"
        src = img.get_attribute("src")
        assert src and src != src0, "the figure was not redrawn"
        assert elapsed < 10.0, f"the redraw took {elapsed:.1f} s"
    finally:
        page.close()
