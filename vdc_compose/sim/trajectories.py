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


def _table(segments: tuple[Segment, ...], times: np.ndarray, move, moving_rows):
    """``(q, dq, ddq)`` at every time of ``times``, row by row equal to the scalar call:
    ``move(t, segment)`` gives a moving row's scalars ``(p, dp, ddp)``, ``moving_rows(segment,
    p, dp, ddp)`` (columns of scalars) the rows; held rows: origin or target, zeros."""
    n = segments[0].origin.size
    q, dq, ddq = np.empty((len(times), n)), np.zeros((len(times), n)), np.zeros((len(times), n))
    rows: dict[int, list] = {}  # segment -> [row, p, dp, ddp] of its moving rows
    for r, t in enumerate(times.tolist()):
        for i, segment in enumerate(segments):
            if t < segment.end:
                if t < segment.start:
                    q[r] = segment.origin
                else:
                    rows.setdefault(i, []).append((r, *move(t, segment)))
                break
        else:
            q[r] = segments[-1].target
    for i, values in rows.items():
        segment = segments[i]
        index = [v[0] for v in values]
        p, dp, ddp = (np.array([v[c] for v in values])[:, None] for c in (1, 2, 3))
        q[index], dq[index], ddq[index] = moving_rows(segment, p, dp, ddp)
    return q, dq, ddq


def _quintic_rows(segment: Segment, p, dp, ddp):
    delta = segment.target - segment.origin
    return segment.origin + delta * p, delta * dp, delta * ddp


def _ramp_rows(segment: Segment, p, dp, ddp):
    delta = segment.target - segment.origin
    return segment.origin + delta * p, delta / (segment.end - segment.start), 0.0


def _quintic_scalars(t: float, segment: Segment) -> tuple[float, float, float]:
    duration = segment.end - segment.start
    s = min(max((t - segment.start) / duration, 0.0), 1.0)
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddp = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    return p, dp, ddp


def _ramp_scalars(t: float, segment: Segment) -> tuple[float, float, float]:
    return (t - segment.start) / (segment.end - segment.start), 0.0, 0.0


def quintic(t: float, segment: Segment):
    p, dp, ddp = _quintic_scalars(t, segment)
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

    def table(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at every time of ``times`` (rows), equal to calling it at each."""
        return _table(self.segments, times, _quintic_scalars, _quintic_rows)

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

    def table(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at every time of ``times`` (rows), equal to calling it at each."""
        return _table(self.segments, times, _ramp_scalars, _ramp_rows)

    @staticmethod
    def through(waypoints, times) -> Ramps:
        points = [np.asarray(w, dtype=float) for w in waypoints]
        return Ramps(tuple(Segment(t0, t1, a, b) for (t0, t1), a, b in zip(times, points, points[1:])))


def reference_table(reference, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``reference`` at every time of ``times``: its own ``table`` or one call per time."""
    own = getattr(reference, "table", None)
    if own is not None:
        return own(times)
    rows = [reference(t) for t in times.tolist()]
    return tuple(np.array([np.asarray(row[c], dtype=float) for row in rows]) for c in range(3))
