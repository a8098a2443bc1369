"""The slew cycles of the backlash experiments (P-II Fig. 5) as a reference in code: what
``scenarios/backlash_*.yaml`` write out as waypoints (tests/test_backlash_sim.py checks that
the files and this agree), for benchmarks and studies that drive the plant directly."""

from __future__ import annotations

import math

import numpy as np

from vdc_compose.sim.trajectories import PointToPoint

BACKLASH_HOLD = 2.0  # s at each waypoint after its ramp
BACKLASH_WINDOW = 1.0  # s: the steady-state window is the last second of every hold
BACKLASH_CYCLE = (10.0, 0.0, -10.0, 0.0)  # deg, slew waypoints of one cycle (P-II Fig. 5)


def backlash_reference(ramp: float, cycles: int, hold: float = BACKLASH_HOLD, start: float = 0.5,
                       cycle: tuple[float, ...] = BACKLASH_CYCLE):  # fmt: skip
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg (quintic ramps of ``ramp`` s, each followed by a
    ``hold``), ``cycles`` times; lift and tilt held at 0.3, -1.2 rad. Returns the reference, its
    duration, the steady-state windows ``(t0, t1)`` (the last ``BACKLASH_WINDOW`` of every hold)
    and q0."""
    q0 = np.array([0.0, 0.3, -1.2])
    slew = [0.0] + [math.radians(d) for _ in range(cycles) for d in cycle]
    points = [np.array([s, q0[1], q0[2]]) for s in slew]
    times, windows, t = [], [], start
    for _ in slew[1:]:
        times.append((t, t + ramp))
        t += ramp + hold
        windows.append((t - min(BACKLASH_WINDOW, hold), t))
    return PointToPoint.through(points, times), t, windows, q0
