"""Exercises of Chapter 5 (registered on import of :mod:`twolink.exercises`)."""

from __future__ import annotations

import numpy as np

from . import Exercise, register


def _ch5_via_point():
    from ..geometry import Circle, via_point

    return via_point((-2.0, 0.0), (2.0, 0.0), Circle(0.0, 0.0, 1.0), 0.0, "left")


def _ch5_classify():
    from ..geometry import Circle
    from ..obstacle import classify

    return classify(Circle(1.20, 0.30, 0.08))


def _ch5_kasa_span():
    from ..geometry import fit_bias_study

    grid = np.arange(30.0, 181.0, 15.0)
    kasa = np.nanmedian(fit_bias_study(grid, ["kasa"], trials=100, seed=0)["kasa"], axis=1) / 0.15
    return float(grid[np.argmax(np.abs(kasa - 1.0) < 0.1)])


def _ch5_reactive_without_link_barriers():
    from collections import Counter

    from ..obstacle import Sensor, run_avoidance

    reasons = Counter()
    for seed in range(50):  # the blocking rows of evaluate(50, strategies=["reactive"], link_cbf=False), run only
        s = Sensor.random(seed)
        if s.case == "blocking":
            r = run_avoidance(s.circle, strategy="reactive", seed=seed, noise=0.001, link_cbf=False)
            if r.outcome == "stopped":
                reasons[r.stop_reason] += 1
    return reasons.most_common(1)[0][0]


register(
    Exercise(
        "5.1",
        "via point on the left of B = (-2, 0) -> C = (2, 0) around the unit circle at the origin, in m",
        _ch5_via_point,
        atol=1e-3,
        rtol=0.0,
        hint="D is where the two tangents meet, not the tangent point: by symmetry on the y axis, at 2 tan 30 deg.",
        wrong=lambda: np.array([0.0, 1.0]),  # the top of the circle
    )
)
register(
    Exercise(
        "5.2",
        "case of the obstacle Circle(1.20, 0.30, 0.08) for trajectory A",
        _ch5_classify,
        hint='Compare its inner edge sqrt(1.2^2 + 0.3^2) - 0.08 with the dead-zone radius. Answer "clear", "avoidable" or "blocking".',
        wrong=lambda: "avoidable",
    )
)
register(
    Exercise(
        "5.3",
        "first arc span (30, 45, ..., 180 deg) where the median Kasa radius is within 10 % of the truth, in deg",
        _ch5_kasa_span,
        atol=0.5,
        rtol=0.0,
        hint="Run fit_bias_study(np.arange(30.0, 181.0, 15.0), ['kasa'], trials=100, seed=0) and compare the median / 0.15 with 1.",
        wrong=lambda: 30.0,
    )
)
register(
    Exercise(
        "5.4",
        "stop reason of most stopped blocking runs, reactive strategy without link barriers, seeds 0-49",
        _ch5_reactive_without_link_barriers,
        hint="Count r['stop_reason'] over the rows of evaluate(50, strategies=['reactive'], link_cbf=False) whose case is blocking.",
        wrong=lambda: "d < 5 mm + braking distance",  # the end-effector's fail-safe
    )
)
