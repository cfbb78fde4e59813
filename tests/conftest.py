from __future__ import annotations

import numpy as np
import pytest

from twolink import RobotParams


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def random_params(rng) -> RobotParams:
    """A random but physical parameter set (every field away from the course's defaults)."""
    L1, L2 = rng.uniform(0.3, 2.0, 2)
    return RobotParams(
        L1=L1,
        L2=L2,
        m1=rng.uniform(0.2, 5),
        m2=rng.uniform(0.2, 5),
        rc1=rng.uniform(0, L1),
        rc2=rng.uniform(0, L2),
        I1=rng.uniform(0, 1),
        I2=rng.uniform(0, 1),
        g=rng.uniform(0, 20),
        friction=rng.uniform(0, 0.5),
    )
