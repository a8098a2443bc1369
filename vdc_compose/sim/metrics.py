"""The metric library of scenario files: functions of one run's trace (per joint or per
actuator), and the combinations (ratios, worst of a group) over a result's metrics."""

from __future__ import annotations

import math

import numpy as np

from vdc_compose.sim.closed_loop import Trace

SATURATED = 0.999  # |u| at or above this counts as a saturated valve


def rmse_deg(trace: Trace) -> np.ndarray:
    """Root-mean-square tracking error per joint [deg] (the same number in mm would need a
    prismatic scale; the shipped scenarios report degrees of the joint variable)."""
    error = trace.q_d - trace.q
    return np.degrees(np.sqrt(np.mean(error**2, axis=0)))


def max_error_deg(trace: Trace) -> np.ndarray:
    """Largest absolute tracking error per joint [deg]."""
    return np.degrees(np.abs(trace.q_d - trace.q).max(axis=0))


def valve_saturation_s(trace: Trace) -> np.ndarray:
    """Time each valve command spends at its limit [s]."""
    period = float(trace.time[1] - trace.time[0]) if len(trace.time) > 1 else 0.0
    return np.count_nonzero(np.abs(trace.u) >= SATURATED, axis=0) * period


def valve_peak(trace: Trace) -> np.ndarray:
    """Largest |u| of each valve command over the run [1: the whole command range]."""
    return np.abs(trace.u).max(axis=0) if len(trace.time) else np.zeros(len(trace.actuator_names))


PER_JOINT = {"rmse_deg": rmse_deg, "max_error_deg": max_error_deg}
PER_ACTUATOR = {"valve_saturation_s": valve_saturation_s, "valve_peak": valve_peak}


def of_run(name: str, run: str, trace: Trace) -> dict[str, float]:
    """``<name>.<run>.<joint or actuator>`` for one library metric."""
    if name in PER_JOINT:
        return {f"{name}.{run}.{j}": float(v) for j, v in zip(trace.joint_names, PER_JOINT[name](trace))}
    return {f"{name}.{run}.{a}": float(v) for a, v in zip(trace.actuator_names, PER_ACTUATOR[name](trace))}


def ratio(metrics: dict[str, float], metric: str, of: str, over: str, joints: list[str]) -> dict[str, float]:
    """``ratio.<of>_over_<over>.<joint>`` = metric of one run / metric of the other; for a metric
    of one value per run (``<metric>.<run>``), ``ratio.<of>_over_<over>``."""
    if f"{metric}.{of}" in metrics and f"{metric}.{over}" in metrics:
        return {f"ratio.{of}_over_{over}": metrics[f"{metric}.{of}"] / metrics[f"{metric}.{over}"]}
    return {f"ratio.{of}_over_{over}.{j}": metrics[f"{metric}.{of}.{j}"] / metrics[f"{metric}.{over}.{j}"]
            for j in joints}  # fmt: skip


def worst(metrics: dict[str, float], prefix: str, joints, label: str) -> dict[str, float]:
    """``<prefix>.<label>`` = the largest ``<prefix>.<joint>`` over ``joints``."""
    return {f"{prefix}.{label}": max(metrics[f"{prefix}.{j}"] for j in joints)}


def tcp_error_mm(positions: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """RMS and largest distance of the TCP from its reference along a run [mm]."""
    errors = positions - reference
    rms = float(1e3 * np.sqrt(np.mean(np.sum(errors**2, axis=1))))
    return rms, float(1e3 * np.sqrt(np.sum(errors**2, axis=1)).max())


def sway_peak_deg(trace: Trace, passive: list[int], q0: np.ndarray) -> float:
    """Largest swing of the passive joints away from their start position [deg]."""
    return float(np.degrees(np.abs(trace.q[:, passive] - q0[passive]).max()))


def settling_time(time: np.ndarray, value: np.ndarray, final: float, band: float, start: float) -> float:
    """Time from ``start`` after which ``value`` stays within ``final +- band`` (inf: never)."""
    outside = np.flatnonzero(np.abs(value - final) > band)
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == len(time) - 1:
        return math.inf
    return float(time[last + 1] - start)


def overshoot(value: np.ndarray, final: float, direction: float) -> float:
    """How far ``value`` goes past ``final`` in the ``direction`` of the move (0 if never)."""
    return float(max((np.sign(direction) * (value - final)).max(), 0.0))


def speedup(slow: float, fast: float, available: float) -> tuple[float, bool]:
    """``slow / fast`` settling times; when the slow run never settles, the time it had
    (``available``) is taken and the result is a lower bound; 0 when the fast one never settles."""
    bound = not math.isfinite(slow)
    return ((available if bound else slow) / fast if math.isfinite(fast) else 0.0), bound
