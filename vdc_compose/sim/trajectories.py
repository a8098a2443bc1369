"""Reference trajectories: point-to-point quintic segments (zero velocity and
acceleration at both ends), as in the reference experiments."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Segment:
    start: float  # s
    end: float  # s
    origin: np.ndarray
    target: np.ndarray


def quintic(t: float, segment: Segment):
    duration = segment.end - segment.start
    s = min(max((t - segment.start) / duration, 0.0), 1.0)
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddp = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    delta = segment.target - segment.origin
    return segment.origin + delta * p, delta * dp, delta * ddp


@dataclass(frozen=True)
class PointToPoint:
    """A sequence of quintic moves between waypoints; holds the last waypoint after."""

    segments: tuple[Segment, ...]

    def __call__(self, t: float):
        for segment in self.segments:
            if t < segment.end:
                if t < segment.start:
                    return segment.origin.copy(), np.zeros_like(segment.origin), np.zeros_like(segment.origin)
                return quintic(t, segment)
        last = self.segments[-1]
        return last.target.copy(), np.zeros_like(last.target), np.zeros_like(last.target)

    @staticmethod
    def through(waypoints, times) -> PointToPoint:
        """Moves ``waypoints[i] -> waypoints[i+1]`` during ``times[i]`` = (start, end)."""
        points = [np.asarray(w, dtype=float) for w in waypoints]
        return PointToPoint(tuple(Segment(t0, t1, a, b) for (t0, t1), a, b in zip(times, points, points[1:])))


@dataclass(frozen=True)
class Ramps:
    """A sequence of constant-speed moves between waypoints (linear ramps); holds the last."""

    segments: tuple[Segment, ...]

    def __call__(self, t: float):
        for segment in self.segments:
            if t < segment.end:
                if t < segment.start:
                    return segment.origin.copy(), np.zeros_like(segment.origin), np.zeros_like(segment.origin)
                duration = segment.end - segment.start
                s = (t - segment.start) / duration
                delta = segment.target - segment.origin
                return segment.origin + delta * s, delta / duration, np.zeros_like(delta)
        last = self.segments[-1]
        return last.target.copy(), np.zeros_like(last.target), np.zeros_like(last.target)

    @staticmethod
    def through(waypoints, times) -> Ramps:
        points = [np.asarray(w, dtype=float) for w in waypoints]
        return Ramps(tuple(Segment(t0, t1, a, b) for (t0, t1), a, b in zip(times, points, points[1:])))
