"""Root pytest configuration, shared by the tests and the package's doctests."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every matplotlib figure after each test or doctest (figures opened by pyplot are kept otherwise)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
