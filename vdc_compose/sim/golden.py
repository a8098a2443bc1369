"""Regression on generated trajectories: golden metrics and down-sampled traces.

``tests/golden/<scenario>/`` holds ``summary.json`` and ``trace.csv`` (every 50 ms). A
fresh simulation matches when every metric is within ``METRIC_RTOL`` (relative, with a
small absolute floor) and every joint position in the trace within ``Q_ATOL``.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from vdc_compose.sim import report
from vdc_compose.sim.result import ScenarioResult

GOLDEN_EVERY = 50  # ms between rows of the golden trace
METRIC_RTOL = 1e-3
METRIC_ATOL = 1e-6
Q_ATOL = 1e-4  # rad (m for prismatic joints)


def golden_files(result: ScenarioResult) -> dict[str, bytes]:
    """The golden summary holds the metrics only (acceptance and timings are not regressions)."""
    summary = {key: value for key, value in report.summary(result).items() if key in ("scenario", "variant", "metrics")}
    return {
        "summary.json": (json.dumps(summary, indent=2) + "\n").encode(),
        "trace.csv": report.trace_csv(result, every=GOLDEN_EVERY).encode(),
    }


def compare(result: ScenarioResult, golden_dir: Path) -> list[str]:
    """Readable differences between ``result`` and the golden files (empty: matches)."""
    golden_dir = Path(golden_dir)
    if not (golden_dir / "summary.json").is_file():
        return [f"{golden_dir}: no golden files; run with --update-golden to create them"]
    expected = json.loads((golden_dir / "summary.json").read_text())["metrics"]
    problems = compare_metrics(expected, report.summary(result)["metrics"])
    golden_trace = (golden_dir / "trace.csv").read_text()
    return problems + compare_traces(golden_trace, report.trace_csv(result, every=GOLDEN_EVERY))


def _finite(value) -> bool:
    return value is not None and math.isfinite(value)


def compare_metrics(expected: dict[str, float], actual: dict[str, float]) -> list[str]:
    problems = []
    for name in sorted(set(expected) | set(actual)):
        if name not in actual or name not in expected:
            problems.append(f"metric {name}: {'missing now' if name not in actual else 'new'}")
            continue
        e, a = expected[name], actual[name]
        e_set, a_set = _finite(e), _finite(a)
        if not (e_set and a_set):  # a metric that did not happen (a run that never settled) is null
            if e_set != a_set:
                problems.append(f"metric {name}: golden {e}, now {a}")
            continue
        if abs(a - e) > METRIC_RTOL * abs(e) + METRIC_ATOL:
            problems.append(f"metric {name}: golden {e:.6g}, now {a:.6g} ({(a - e) / (abs(e) or 1):+.2%})")
    return problems


def compare_traces(golden_text: str, fresh_text: str) -> list[str]:
    golden = list(csv.DictReader(io.StringIO(golden_text)))
    fresh = list(csv.DictReader(io.StringIO(fresh_text)))
    if len(golden) != len(fresh):
        return [f"trace: {len(golden)} golden rows, {len(fresh)} now"]
    worst: dict[str, tuple[float, str]] = {}
    for g, f in zip(golden, fresh):
        for column in g:
            if ".q." not in column:
                continue
            delta = abs(float(g[column]) - float(f[column]))
            if delta > worst.get(column, (0.0, ""))[0]:
                worst[column] = (delta, g["time"])
    return [f"trace {column}: differs by {delta:.3g} at t = {t} s (tolerance {Q_ATOL:g})"
            for column, (delta, t) in sorted(worst.items()) if delta > Q_ATOL]  # fmt: skip
