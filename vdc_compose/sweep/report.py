"""The report of a sweep folder: per variant x scenario the pass rate and the worst runs by
a metric, and plots (matplotlib, Agg) of every metric's distribution and of the ranking
metric against each perturbed parameter, so a user sees where a controller breaks."""

from __future__ import annotations

import math
import os
import secrets
from pathlib import Path

from vdc_compose.scenario import expressions
from vdc_compose.sweep.store import SweepFolderError, read_results
from vdc_compose.variant.loader import Location


def ranking_metric(rows: list[dict], chosen: str | None) -> str | None:
    """The metric column worst cases are ranked by: ``chosen``, else the left side of the
    scenario's first acceptance expression when it is a metric name, else the first metric."""
    metrics = sorted({k[len("metric.") :] for row in rows for k, v in row.items() if k.startswith("metric.")})
    if chosen is not None:
        return chosen
    for row in rows:
        for check in row.get("acceptance") or []:
            tree = expressions.parse(check["expression"]).body
            left = tree.left if hasattr(tree, "left") else None
            name = expressions.dotted(left) if left is not None else None
            if name is not None:
                try:
                    values = {m: 0.0 for m in metrics}
                    expressions.lookup(name, values)
                    parts = name.split(".")
                    return name if name in values else ".".join([parts[1], parts[0], *parts[2:]])
                except expressions.ExpressionError:
                    pass
            break
    return metrics[0] if metrics else None


def _finite(value) -> bool:
    return value is not None and isinstance(value, int | float) and math.isfinite(value)


def report(root: str | Path, metric: str | None = None, worst: int = 3, plots: bool = True) -> tuple[list[str], list]:
    """The report's lines, and the plot files written to ``root/report/``."""
    table = read_results(root)
    rows = table.to_pylist()
    params = [c for c in table.column_names if c.startswith("param.")]
    lines, written, groups = [], [], {}
    for row in rows:
        groups.setdefault((row["variant"], row["scenario"]), []).append(row)
    for (variant, scenario), group in sorted(groups.items()):
        key = ranking_metric(group, metric)
        if metric is not None and not any(_finite(r.get(f"metric.{metric}")) for r in group):
            known = sorted({k[7:] for r in group for k in r if k.startswith("metric.")})
            raise SweepFolderError(Location(Path(root), 1), "--metric", f"no metric '{metric}' in the runs of "
                                   f"{variant} x {scenario}; its metrics: {', '.join(known[:12])}")  # fmt: skip
        failed = [r for r in group if r.get("error_type")]
        judged = [r for r in group if r.get("passed") is not None]
        passed = sum(1 for r in judged if r["passed"])
        # a failed run did not pass: the rate is over every run of the group
        rate = f"{passed}/{len(group)} passed ({100 * passed / len(group):.0f} %)" if judged else "no acceptance"
        lines.append(f"{variant} x {scenario}: {len(group)} runs, {len(failed)} failed, {rate}")
        ranked = sorted((r for r in group if _finite(r.get(f"metric.{key}"))), key=lambda r: -r[f"metric.{key}"])
        if key is not None and ranked:
            lines.append(f"  worst by {key}:")
        for r in ranked[:worst]:
            values = ", ".join(f"{p[6:]} = {r[p]:.6g}" for p in params if r.get(p) is not None)
            verdict = "" if r.get("passed") is None else (" PASS" if r["passed"] else " FAIL")
            lines.append(f"    sample {r['sample']}: {r[f'metric.{key}']:.6g}{verdict}  ({values})")
        for r in failed[:worst]:
            lines.append(f"    sample {r['sample']} failed: {r['error_type']}: {(r.get('error') or '')[:160]}")
    if plots and rows:
        written = _plots(Path(root) / "report", rows, params, metric)
    return lines, written


def _save(figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.stem}.{secrets.token_hex(6)}.tmp.png"
    try:
        figure.savefig(tmp, dpi=100)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _plots(folder: Path, rows: list[dict], params: list[str], metric: str | None) -> list[Path]:
    """Per scenario: a histogram of each metric (one colour per variant) and the ranking
    metric against each perturbed parameter (failed runs marked on the axis)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for scenario in sorted({r["scenario"] for r in rows}):
        group = [r for r in rows if r["scenario"] == scenario]
        variants = sorted({r["variant"] for r in group})
        metrics = sorted({k for r in group for k, v in r.items() if k.startswith("metric.") and _finite(v)})
        for column in metrics:
            figure, axes = plt.subplots(figsize=(6, 3.5))
            for variant in variants:
                values = [r[column] for r in group if r["variant"] == variant and _finite(r.get(column))]
                axes.hist(values, bins=min(30, max(5, len(values) // 3)), alpha=0.6, label=variant)
            axes.set_xlabel(column[7:])
            axes.set_ylabel("runs")
            axes.set_title(f"{scenario}: distribution")
            axes.legend(fontsize=7)
            figure.tight_layout()
            written.append(_save(figure, folder / scenario / f"dist_{column[7:]}.png"))
            plt.close(figure)
        key = ranking_metric(group, metric)
        for param in params:
            if key is None:
                break
            figure, axes = plt.subplots(figsize=(6, 3.5))
            for variant in variants:
                ok = [r for r in group if r["variant"] == variant and _finite(r.get(f"metric.{key}"))]
                axes.plot([r[param] for r in ok], [r[f"metric.{key}"] for r in ok], "o", ms=4, label=variant)
                bad = [r for r in group if r["variant"] == variant and r.get("error_type") and _finite(r.get(param))]
                if bad:
                    axes.plot([r[param] for r in bad], [0.0] * len(bad), "x", color="red", label=f"{variant} failed")
            axes.set_xlabel(param[6:])
            axes.set_ylabel(key)
            axes.set_title(f"{scenario}: {key} against {param[6:]}")
            axes.legend(fontsize=7)
            figure.tight_layout()
            written.append(_save(figure, folder / scenario / f"{key}_vs_{param[6:]}.png"))
            plt.close(figure)
    return written
