"""Root pytest configuration, shared by the tests, the package's doctests and nbval's notebooks."""

from __future__ import annotations

import os

import pytest

from tests.kernels import no_figures_ipythondir


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    """nbval starts a notebook's kernel in the setup of its first cell: start it without figures."""
    if item.path.suffix != ".ipynb":
        yield
        return
    old = os.environ.get("IPYTHONDIR")
    os.environ["IPYTHONDIR"] = no_figures_ipythondir()
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("IPYTHONDIR", None)
        else:
            os.environ["IPYTHONDIR"] = old


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every matplotlib figure after each test or doctest (figures opened by pyplot are kept otherwise)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
