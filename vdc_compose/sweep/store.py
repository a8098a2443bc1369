"""The sweep's folder: ``sweep.json`` (the marker and the definition), one Parquet file per
finished run in ``runs/`` (written atomically), the traces as a partitioned dataset
``traces/variant=/scenario=/sample=/``, and ``results.parquet``, the one table of every run.

Only files this module wrote are ever replaced; a folder that is not a sweep's is refused.
"""

from __future__ import annotations

import json
import os
import secrets
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from vdc_compose.variant.loader import Location, VariantError

MARKER = "sweep.json"
RESULTS = "results.parquet"
ACCEPTANCE = pa.list_(pa.struct([("expression", pa.string()), ("holds", pa.bool_())]))
FIXED = {  # column -> type; metric.<key> are float64, param.<path> as drawn
    "sweep": pa.string(), "variant": pa.string(), "scenario": pa.string(), "sample": pa.int64(),
    "grid_point": pa.int64(), "draw": pa.int64(), "run_key": pa.string(), "passed": pa.bool_(),
    "acceptance": ACCEPTANCE, "error_type": pa.string(), "error": pa.string(), "run_hash": pa.string(),
    "variant_hash": pa.string(), "plant_hash": pa.string(), "scenario_hash": pa.string(),
    "controller_hash": pa.string(), "controller": pa.string(), "vdc_compose_version": pa.string(),
    "casadi_version": pa.string(), "seed": pa.int64(), "sensor_seed": pa.int64(), "simulated_s": pa.float64(),
    "wall_s": pa.float64(), "worker": pa.string(), "plants_loaded": pa.int64(),
}  # fmt: skip


class SweepFolderError(VariantError):
    """An output folder that is not this sweep's: nothing is written into it."""


def run_key(variant: str, scenario: str, sample: int) -> str:
    """The file stem of a run: names are ``[a-z][a-z0-9_]*``, so ``__`` separates them."""
    return f"{variant}__{scenario}__{sample:06d}"


def _atomic(path: Path, write) -> None:
    """``write(temporary path)`` beside ``path``, then rename over it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def row_table(row: dict) -> pa.Table:
    """One row as a table with every fixed column (null when the run did not set it) typed,
    the others inferred: a table of runs that all succeeded still has ``error_type``."""
    row = {**dict.fromkeys(FIXED), **row}
    fields = []
    for name, value in row.items():
        if name in FIXED:
            fields.append(pa.field(name, FIXED[name]))
        elif name.startswith("metric."):
            fields.append(pa.field(name, pa.float64()))
        else:
            fields.append(pa.field(name, pa.int64() if isinstance(value, int) else pa.float64()))
    return pa.Table.from_pylist([row], schema=pa.schema(fields))


class SweepFolder:
    """Reads and writes one sweep's output folder."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.runs = self.root / "runs"
        self.traces = self.root / "traces"

    def open(self, definition: dict) -> None:
        """Claim the folder for the sweep ``definition`` (its name first): refuse a folder that
        holds other files or another sweep's results. Runs whose inputs changed are refused
        run by run (their ``run_hash``), so a sweep may grow (more samples) and resume."""
        marker = self.root / MARKER
        where = Location(marker if marker.exists() else self.root, 1)
        if marker.exists():
            try:
                stored = json.loads(marker.read_text())
            except (OSError, ValueError) as error:
                raise SweepFolderError(where, "", f"cannot read the sweep marker ({error})") from None
            if stored.get("name") != definition["name"]:
                other = stored.get("name")
                raise SweepFolderError(where, "name", f"{self.root} holds the results of sweep '{other}', "
                                       f"not '{definition['name']}'; give another -o DIR")  # fmt: skip
            return
        if self.root.exists() and any(self.root.iterdir()):
            raise SweepFolderError(where, "", f"{self.root} exists, is not empty and holds no {MARKER}: it is not a "
                                   "sweep's folder, nothing is written into it; give another -o DIR")  # fmt: skip
        _atomic(marker, lambda tmp: tmp.write_text(json.dumps(definition, indent=2, sort_keys=True) + "\n"))

    def finished(self) -> dict[str, dict]:
        """run key -> stored row of every run recorded so far (temporary files ignored)."""
        if not self.runs.is_dir():
            return {}
        out = {}
        for path in sorted(self.runs.glob("*.parquet")):
            if not path.name.startswith("."):
                out[path.stem] = pq.read_table(path).to_pylist()[0]
        return out

    def trace_dir(self, variant: str, scenario: str, sample: int) -> Path:
        return self.traces / f"variant={variant}" / f"scenario={scenario}" / f"sample={sample}"

    def write_run(self, row: dict, trace: pa.Table | None) -> None:
        """The trace, then the row: a row on disk means its run is complete."""
        if trace is not None:
            folder = self.trace_dir(row["variant"], row["scenario"], row["sample"])
            _atomic(folder / "part-0.parquet", lambda tmp: pq.write_table(trace, tmp))
        _atomic(self.runs / f"{row['run_key']}.parquet", lambda tmp: pq.write_table(row_table(row), tmp))

    def write_results(self, keys: set[str]) -> tuple[Path, int]:
        """``results.parquet``: the recorded runs among ``keys`` (the sweep's), sorted by
        variant, scenario, sample."""
        files = [self.runs / f"{key}.parquet" for key in sorted(keys)]
        tables = [pq.read_table(p) for p in files if p.exists()]
        table = pa.concat_tables(tables, promote_options="default") if tables else row_table({"sweep": ""}).slice(0, 0)
        if tables:
            table = table.sort_by([("variant", "ascending"), ("scenario", "ascending"), ("sample", "ascending")])
        target = self.root / RESULTS
        _atomic(target, lambda tmp: pq.write_table(table, tmp))
        return target, table.num_rows


def read_results(root: str | Path) -> pa.Table:
    """The results table of a sweep folder (``results.parquet``, or the run files when the
    sweep was interrupted before writing it)."""
    folder = SweepFolder(root)
    marker = folder.root / MARKER
    if not marker.exists():
        raise SweepFolderError(Location(folder.root, 1), "", f"{folder.root} is not a sweep folder (no {MARKER})")
    runs = [p for p in sorted(folder.runs.glob("*.parquet")) if not p.name.startswith(".")]
    results = folder.root / RESULTS
    if results.exists() and (not runs or results.stat().st_mtime >= max(p.stat().st_mtime for p in runs)):
        return pq.read_table(results)
    if not runs:
        raise SweepFolderError(Location(marker, 1), "", f"{folder.root} holds no finished run yet")
    return pa.concat_tables([pq.read_table(p) for p in runs], promote_options="default")
