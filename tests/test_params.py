from __future__ import annotations

import math
from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

from twolink import ParameterError, RobotParams


def test_defaults_are_the_course_values():
    p = RobotParams()
    assert (p.L1, p.L2, p.m1, p.m2, p.rc1, p.rc2, p.I1, p.I2, p.g, p.friction) == (1, 0.6, 2, 1, 0.5, 0.3, 0.5, 0.3, 9.8, 0.1)
    assert p.q1_limits == pytest.approx((-math.pi / 3, math.pi / 3))
    assert p.q2_limits == pytest.approx((-math.pi / 2, math.pi / 2))
    assert p.as_array().shape == (14,)


def test_frozen_and_replace():
    p = RobotParams()
    with pytest.raises(FrozenInstanceError):
        p.L1 = 2.0
    assert replace(p, L1=1.005).L1 == 1.005


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("m1", -1.0, "m1 must be"),
        ("I2", -0.1, "I2 must be"),
        ("L1", 0.0, "L1 must be"),
        ("L2", np.nan, "L2 must be"),
        ("rc1", 1.5, "rc1 must lie on its link"),
        ("rc2", -0.1, "rc2 must be"),
        ("g", np.inf, "g must be"),
        ("friction", -1, "friction must be"),
        ("q1_limits", (1.0, -1.0), "lower < upper"),
        ("q2_limits", 3.0, "pair"),
        ("m2", "heavy", "m2 must be"),
        ("m2", True, "m2 must be"),
    ],
)
def test_non_physical_values_name_the_field(field, value, match):
    with pytest.raises(ParameterError, match=match):
        RobotParams(**{field: value})
    assert issubclass(ParameterError, ValueError)
