"""Scenario outputs: ``summary.json``, ``trace.csv`` and PNG plots, written atomically."""

from __future__ import annotations

import csv
import io
import json
import math

from vdc_compose.sim.result import ScenarioResult

TRACE_EVERY = 10  # ms between rows of trace.csv


def summary(result: ScenarioResult, **extra) -> dict:
    """``summary.json``: scenario, variant, metrics, and the acceptance results where the
    scenario states any (plus ``extra`` fields such as ``simulated_s`` and ``wall_s``)."""
    out = {"scenario": result.scenario, "variant": result.variant,
           "metrics": {k: _round(v) for k, v in sorted(result.metrics.items())}}  # fmt: skip
    if result.acceptance:
        out["acceptance"] = dict(result.acceptance)
        out["accepted"] = all(result.acceptance.values())
    out.update(extra)
    return out


def _round(value: float) -> float | None:
    """Six significant digits; a non-finite metric (e.g. a run that never settles) is null."""
    return float(f"{value:.6g}") if math.isfinite(value) else None


def trace_csv(result: ScenarioResult, every: int = TRACE_EVERY) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    first = next(iter(result.runs.values()))
    header = ["time"]
    for name, trace in result.runs.items():
        header += [f"{name}.q.{j}" for j in trace.joint_names]
        header += [f"{name}.u.{a}" for a in trace.actuator_names]
    header += [f"q_d.{j}" for j in first.joint_names]
    writer.writerow(header)
    for k in range(0, len(first.time), every):
        row = [f"{first.time[k]:.3f}"]
        for trace in result.runs.values():
            row += [f"{v:.7g}" for v in trace.q[k]] + [f"{v:.5g}" for v in trace.u[k]]
        row += [f"{v:.7g}" for v in first.q_d[k]]
        writer.writerow(row)
    return buffer.getvalue()


def plots(result: ScenarioResult) -> dict[str, bytes]:
    """One PNG per joint: tracking error of every run, in degrees (or mm), same axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    images = {}
    first = next(iter(result.runs.values()))
    for j, joint in enumerate(first.joint_names):
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        linear = joint in first.linear_joints
        scale, unit = (1e3, "mm") if linear else (180 / math.pi, "deg")
        top.plot(first.time, scale * first.q_d[:, j], "k--", label="reference")
        for name, trace in result.runs.items():
            top.plot(trace.time, scale * trace.q[:, j], label=name)
            bottom.plot(trace.time, scale * (trace.q_d[:, j] - trace.q[:, j]), label=name)
        top.set_ylabel(f"{joint} [{unit}]")
        top.legend(loc="best", fontsize=8)
        top.set_title(f"{result.scenario} ({result.variant}): joint {joint}")
        bottom.set_ylabel(f"tracking error [{unit}]")
        bottom.set_xlabel("time [s]")
        bottom.legend(loc="best", fontsize=8)
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=100, metadata={"Software": None})
        plt.close(fig)
        images[f"error_{joint}.png"] = buffer.getvalue()
    for stem, (label, runs) in result.series.items():
        fig, ax = plt.subplots(figsize=(8, 4))
        for name, (time, values) in runs.items():
            ax.plot(time, values, label=name)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.set_title(f"{result.scenario} ({result.variant})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=100, metadata={"Software": None})
        plt.close(fig)
        images[f"{stem}.png"] = buffer.getvalue()
    return images


def files(result: ScenarioResult, **extra) -> dict[str, bytes]:
    out = {"summary.json": (json.dumps(summary(result, **extra), indent=2) + "\n").encode(),
           "trace.csv": trace_csv(result).encode()}  # fmt: skip
    out.update(plots(result))
    return out
