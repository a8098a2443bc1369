"""Metrics over time windows of one run: the steady-state error while the reference holds, the
forces of a contact run (peak or mean), the tracking error in free space around a contact, and
the parameters a run has learned by its end. Pure functions of a trace and its signals."""

from __future__ import annotations

import numpy as np

from vdc_compose.sim.closed_loop import Trace

WALL_FORCE = "wall_force"  # Trace.signals key of the true force on the wall [N]


def hold_windows(segments, duration: float, window_s: float) -> list[tuple[float, float]]:
    """The last ``window_s`` of every hold after a move of a point-to-point reference: the hold
    runs from the end of a move to the start of the next one (or the end of the run)."""
    windows = []
    for k, segment in enumerate(segments):
        end = segments[k + 1].start if k + 1 < len(segments) else duration
        windows.append((end - min(window_s, end - segment.end), end))
    return windows


def _mask(time: np.ndarray, window) -> np.ndarray:
    return (time >= window[0]) & (time < window[1])


def steady_state_error(trace: Trace, joint: int, windows, prismatic: bool, signed: bool = False,
                       combine: str = "mean", last: int | None = None) -> float:  # fmt: skip
    """Mean error in every window, then their mean or maximum [deg, or mm when ``prismatic``]."""
    error = trace.q_d[:, joint] - trace.q[:, joint]
    error = error if signed else np.abs(error)
    values = error if prismatic else np.degrees(error)
    held = [values[_mask(trace.time, window)].mean() for window in windows]
    held = held[-last:] if last else held
    combined = float(np.max(held)) if combine == "max" else float(np.mean(held))
    return 1e3 * combined if prismatic else combined


def force(trace: Trace, which: str, estimate: str, statistic: str, window=None) -> float:
    """A force of a contact run [N]: the wall's, the controller's spring estimate (output
    ``estimate``), or the estimate's error; its peak or its mean over ``window``."""
    wall = trace.signals[WALL_FORCE]
    values = {"obstacle": lambda: wall, "spring_estimate": lambda: trace.signals[estimate],
              "estimate_error": lambda: np.abs(trace.signals[estimate] - wall)}[which]()  # fmt: skip
    if window is not None:
        values = values[_mask(trace.time, window)]
    return float(values.max() if statistic == "peak" else values.mean())


def free_space_error(trace: Trace, joint: int, segments, wall_position: float, settle_s: float,
                     prismatic: bool) -> tuple[float, float]:  # fmt: skip
    """Largest |error| before the first contact (the approach), and on the return once the load
    has left the wall and the reference is back in free space, until ``settle_s`` after the
    last move [mm or deg]; NaN for a return that never happens. Without contact, the approach
    ends with the first move and the return starts with the last one."""
    time, wall = trace.time, trace.signals[WALL_FORCE]
    error = (trace.q_d - trace.q)[:, joint]
    touching = np.flatnonzero(wall > 0)
    first_end, last_start, last_end = segments[0].end, segments[-1].start, segments[-1].end
    before = time < (time[touching[0]] if touching.size else first_end)
    after = (time > (time[touching[-1]] if touching.size else last_start)) & (time > last_start)
    after &= (trace.q_d[:, joint] < wall_position) & (time <= last_end + settle_s)
    scale = 1e3 if prismatic else 180 / np.pi
    approach = float(scale * np.abs(error[before]).max())
    back = float(scale * np.abs(error[after]).max()) if after.any() else float("nan")
    return approach, back


def learned(trace: Trace, prefix: str) -> dict[str, float]:
    """The last value of every recorded output ``<prefix>.<name>``, by ``<name>``."""
    return {name[len(prefix) + 1 :]: float(values[-1]) for name, values in trace.signals.items()
            if name.startswith(prefix + ".")}  # fmt: skip
