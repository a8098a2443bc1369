"""Scenario outputs: ``summary.json``, ``trace.csv`` and PNG plots, written atomically."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np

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


def _legend_label(result: ScenarioResult, name: str) -> str:
    """What a run is (``result.legends``), or its name."""
    return result.legends.get(name, name)


def figures(result: ScenarioResult) -> dict[str, object]:
    """The plots as matplotlib figures, by file name: per joint its position against the
    reference and each run's tracking error on a log scale (a VDC error of 0.01 deg and a
    baseline's 1 deg both readable); per actuator its valve command and chamber pressures;
    one per extra series. Every legend says what each controller is."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = {}
    first = next(iter(result.runs.values()))
    for j, joint in enumerate(first.joint_names):
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
        linear = joint in first.linear_joints
        scale, unit = (1e3, "mm") if linear else (180 / math.pi, "deg")
        top.plot(first.time, scale * first.q_d[:, j], "k--", label="reference")
        for name, trace in result.runs.items():
            top.plot(trace.time, scale * trace.q[:, j], label=_legend_label(result, name))
            error = np.abs(scale * (trace.q_d[:, j] - trace.q[:, j]))
            bottom.semilogy(trace.time, np.maximum(error, 1e-6), label=name)
        top.set_ylabel(f"{joint} [{unit}]")
        top.legend(loc="best", fontsize=7)
        top.set_title(f"{result.scenario} ({result.variant}): joint {joint}")
        bottom.set_ylabel(f"|tracking error| [{unit}], log scale")
        bottom.set_xlabel("time [s]")
        bottom.legend(loc="best", fontsize=8)
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3, which="both")
        out[f"error_{joint}.png"] = fig
    for a, actuator in enumerate(first.actuator_names):
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
        for name, trace in result.runs.items():
            (line,) = top.plot(trace.time, trace.u[:, a], label=_legend_label(result, name))
            if trace.pressures.shape[1] >= 2 * (a + 1) and np.any(trace.pressures[:, 2 * a : 2 * a + 2]):
                bottom.plot(trace.time, 1e-5 * trace.pressures[:, 2 * a], color=line.get_color(), label=f"{name} p_a")
                bottom.plot(trace.time, 1e-5 * trace.pressures[:, 2 * a + 1], color=line.get_color(), ls=":",
                            label=f"{name} p_b")  # fmt: skip
        top.set_ylim(-1.05, 1.05)
        top.set_ylabel("valve command u [-1, 1]")
        top.set_title(f"{result.scenario} ({result.variant}): actuator {actuator}")
        top.legend(loc="best", fontsize=7)
        bottom.set_ylabel("chamber pressures [bar]")
        bottom.set_xlabel("time [s]")
        if bottom.lines:
            bottom.legend(loc="best", fontsize=7, ncol=2)
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
        out[f"valves_{actuator}.png"] = fig
    for stem, (label, runs) in result.series.items():
        fig, ax = plt.subplots(figsize=(8, 4))
        for name, (time, values) in runs.items():
            ax.plot(time, values, label=_legend_label(result, name) if name in result.runs else name)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.set_title(f"{result.scenario} ({result.variant})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
        out[f"{stem}.png"] = fig
    return out


def plots(result: ScenarioResult) -> dict[str, bytes]:
    """The figures as PNG files (no timestamps in the metadata: same run, same bytes)."""
    import matplotlib.pyplot as plt

    images = {}
    for name, fig in figures(result).items():
        fig.tight_layout()
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=100, metadata={"Software": None})
        plt.close(fig)
        images[name] = buffer.getvalue()
    return images


def files(result: ScenarioResult, **extra) -> dict[str, bytes]:
    out = {"summary.json": (json.dumps(summary(result, **extra), indent=2) + "\n").encode(),
           "trace.csv": trace_csv(result).encode()}  # fmt: skip
    out.update(plots(result))
    return out
