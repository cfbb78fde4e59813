"""Exercises of Chapter 5 (registered on import of :mod:`twolink.exercises`).

* 5.1 (code): the Kåsa circle fit;
* 5.2 (code): the tangent via point;
* 5.3 (code): an avoidance strategy through the strategy protocol, scored on seeded obstacles by
  :func:`score_strategy`.
"""

from __future__ import annotations

import math

import numpy as np

from ._base import Exercise, register

#: Seeds of the obstacles :func:`score_strategy` runs a strategy on.
SCORE_SEEDS = tuple(range(10))


def _kasa_reference(points):
    from ..geometry import fit_circle

    c = fit_circle(points, "kasa").circle
    return np.array([c.x, c.y, c.r])


def _kasa_wrong(points):
    """Centroid and mean distance to it: fine on a full circle, far too small on an arc."""
    pts = np.asarray(points, dtype=float)
    c = pts.mean(axis=0)
    return np.array([c[0], c[1], float(np.hypot(*(pts - c).T).mean())])


def _kasa_cases(rng):
    xc, yc, r = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.05, 0.5)
    a0 = rng.uniform(0, 2 * math.pi)
    a = a0 + np.linspace(0, rng.uniform(math.radians(40), 2 * math.pi), int(rng.integers(8, 40)))
    pts = np.column_stack([xc + r * np.cos(a), yc + r * np.sin(a)]) + rng.normal(0, 0.002 * r, (a.size, 2))
    return (pts,)


def _via_reference(B, C, xc, yc, r):
    from ..geometry import Circle, via_point

    return via_point(B, C, Circle(xc, yc, r), 0.0, "left")


def _via_wrong(B, C, xc, yc, r):
    """A tangent point seen from B (the one nearer C), not where the two tangents meet."""
    from ..geometry import Circle, tangent_angles

    pts = [np.array([xc + r * math.cos(a), yc + r * math.sin(a)]) for a in tangent_angles(B, Circle(xc, yc, r))]
    return min(pts, key=lambda P: float(np.hypot(*(P - np.asarray(C)))))


def _via_cases(rng):
    while True:
        B, C = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        t = rng.uniform(0.3, 0.7)
        n = np.array([-(C - B)[1], (C - B)[0]]) / np.hypot(*(C - B))
        O = B + t * (C - B) + rng.uniform(-0.2, 0.2) * n  # noqa: E741
        r = rng.uniform(0.1, 0.6)
        if np.hypot(*(B - O)) > 1.5 * r and np.hypot(*(C - O)) > 1.5 * r and np.hypot(*(C - B)) > 1.0:
            return B, C, float(O[0]), float(O[1]), float(r)


def score_strategy(strategy, *, seeds=SCORE_SEEDS, quiet: bool = False) -> bool | None:
    """Run ``strategy`` on the obstacles of ``seeds`` (1 mm noise): does it pass the arena's bar?

    The bar: no collision, and the goal reached on every obstacle the undisturbed arm never comes
    within 5 cm of, and on at least half of the avoidable ones. Prints one line per obstacle.

    Parameters
    ----------
    strategy : object with ``command(obs)``
    seeds : sequence of int
    quiet : bool

    Returns
    -------
    bool or None
        None when the strategy cannot run (no ``command``, or an answer the protocol refuses): its
        error is printed.

    Examples
    --------
    >>> from twolink.avoidance import Nominal
    >>> score_strategy(Nominal(), seeds=(0,), quiet=True)  # stops in front of an avoidable obstacle
    False
    """
    from ..avoidance import random_obstacle, run_avoidance
    from ..avoidance.evaluation import FALSE_STOP_CLEARANCE
    from ..avoidance.scenarios import nominal_clearance
    from ..errors import TwolinkError

    ok, avoidable = True, []
    for seed in seeds:
        circle, case = random_obstacle(seed)
        try:
            res = run_avoidance(circle, strategy=strategy, seed=seed, noise=0.001)
        except TwolinkError as exc:
            print(f"the strategy cannot run: {exc}")
            return None
        far = nominal_clearance(circle) >= FALSE_STOP_CLEARANCE
        if res.outcome == "collided" or (far and res.outcome != "reached"):
            ok = False
        if case == "avoidable":
            avoidable.append(res.outcome == "reached")
        if not quiet:
            print(f"seed {seed:2d} ({case:9s}): {res.outcome}" + (f" ({res.stop_reason})" if res.stop_reason else ""))
    return bool(ok and (not avoidable or np.mean(avoidable) >= 0.5))


def _strategy_reference():
    from ..avoidance import Reactive

    return score_strategy(Reactive(), quiet=True)


register(
    Exercise(
        "5.1",
        "the Kåsa fit: kasa_fit(points) -> (xc, yc, r)",
        lambda: _kasa_reference,
        atol=1e-6,
        rtol=1e-6,
        hint="Solve [x, y, 1] (D, E, F) = x^2 + y^2 by least squares (numpy.linalg.lstsq); then xc = D/2, yc = E/2, "
        "r = sqrt(F + xc^2 + yc^2) with this sign convention.",
        wrong=lambda: _kasa_wrong,
        cases=_kasa_cases,
        signature="kasa_fit(points) -> (xc, yc, r)",
    )
)
register(
    Exercise(
        "5.2",
        "the tangent via point on the left of B -> C: tangent_via_point(B, C, xc, yc, r) -> D",
        lambda: _via_reference,
        atol=1e-7,
        rtol=1e-7,
        hint="Take the tangent points on the left: from B at phi_B - acos(r/|BO|), from C at phi_C + acos(r/|CO|) "
        "(phi: direction from O to the point); then eq. (eq-via) with Delta = wrap(theta_C - theta_B).",
        wrong=lambda: _via_wrong,
        cases=_via_cases,
        signature="tangent_via_point(B, C, xc, yc, r) -> D",
        n_cases=10,
    )
)
register(
    Exercise(
        "5.3",
        "your avoidance strategy passes the arena's bar on seeds 0-9 (score_strategy)",
        _strategy_reference,
        hint="No collision, the goal reached on every obstacle the arm passes 5 cm away, and on half of the avoidable ones: "
        "push away from the reading only when it is close, and along the tangent, not straight back.",
        wrong=lambda: False,
    )
)
