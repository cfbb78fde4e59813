"""Arms other than the course's, for the "any sensible arm" tests (the rebuild test and the chapters' asserts).

Each differs from the course arm in link lengths, masses, inertias and friction. All of them reach
trajectory A's end (L1 + L2 > 1.49 m) and have a dead zone smaller than A's closest approach
(sqrt(L1^2 + L2^2) < 1.21 m), so the chapters' stories still apply; trajectory B stays partly out
of reach, as for the course arm.
"""

from __future__ import annotations

ARMS: dict[str, dict[str, float]] = {
    # lighter everywhere, little friction: the report's fixed gains are too high for it
    "light": dict(L1=1.05, L2=0.55, m1=1.2, m2=0.5, rc1=0.45, rc2=0.25, I1=0.15, I2=0.04, friction=0.05),
    # heavier, more friction
    "heavy": dict(L1=0.95, L2=0.7, m1=3.5, m2=1.8, rc1=0.5, rc2=0.35, I1=0.8, I2=0.35, friction=0.25),
    # nearly equal links, a heavy forearm, almost no friction
    "long_forearm": dict(L1=0.85, L2=0.8, m1=2.2, m2=1.4, rc1=0.4, rc2=0.4, I1=0.3, I2=0.2, friction=0.02),
}
