"""Kernels for the tests that execute notebooks only to check what they compute (nbval, the rebuild test)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def no_figures_ipythondir() -> str:
    """An IPython folder whose kernels show figures as text only (``InlineBackend.figure_formats`` empty).

    The notebooks' figures are not compared by nbval (only the ``# NBVAL_CHECK_OUTPUT`` cells'
    text is), and ``make book``, which ``make test`` depends on, renders every one of them; not
    rasterizing them again saves about a third of each chapter's execution time. Created once
    per process; the tests that look at figures (the JupyterLab ones) start their kernels without it.
    """
    folder = os.environ.get("TWOLINK_NO_FIGURES_IPYTHONDIR")
    if not folder or not Path(folder, "profile_default").is_dir():
        folder = tempfile.mkdtemp(prefix="twolink-ipython-")
        profile = Path(folder, "profile_default")
        profile.mkdir()
        (profile / "ipython_kernel_config.py").write_text("c.InlineBackend.figure_formats = set()\n")
        os.environ["TWOLINK_NO_FIGURES_IPYTHONDIR"] = folder
    return folder
