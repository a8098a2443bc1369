"""Replay a logged CSV of sensor samples through a generated controller.

One row = one 1 ms tick; columns = input signal names (extra columns ignored; a ``time``
or ``t`` column is copied to the output). Missing required columns and non-numeric
cells are errors that name the column and row.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from pathlib import Path

from vdc_compose.runtime.controller import Controller

PASS_THROUGH = ("time", "t")


class ReplayInputError(ValueError):
    """The CSV does not fit the controller's inputs."""


def replay(folder: str | Path, csv_in: str | Path, csv_out: str | Path, real: str = "double"
           ) -> dict:
    controller = Controller(folder, real=real)
    path = Path(csv_in)
    if not path.is_file():
        raise ReplayInputError(f"{path}: no such file")
    with path.open(newline="") as handle:
        reader = csv.reader(handle)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise ReplayInputError(f"{path}: the file is empty; expected a header row") from None
        rows = list(reader)
    needed = controller.sensor_names + controller.reference_names
    missing = [n for n in needed if n not in header]
    if missing:
        raise ReplayInputError(
            f"{path}:1: missing required column(s): {', '.join(missing)} "
            f"(the controller needs {len(needed)} input columns, see manifest.json)"
        )
    column = {name: header.index(name) for name in needed}
    passed = [c for c in PASS_THROUGH if c in header]
    out_header = passed + controller.output_names + ["status"]
    flagged = 0
    out_rows = []
    for number, row in enumerate(rows, start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
        values = {}
        for name, index in column.items():
            try:
                values[name] = float(row[index])
            except (IndexError, ValueError):
                cell = row[index] if index < len(row) else "<missing>"
                raise ReplayInputError(
                    f"{path}:{number}: column '{name}' holds '{cell}'; expected a number"
                ) from None
        sensors = {n: values[n] for n in controller.sensor_names}
        references = {n: values[n] for n in controller.reference_names}
        out = controller.step(sensors, references)
        flagged += out["status"] != 0
        out_rows.append([row[header.index(c)] for c in passed]
                        + [_fmt(out[n]) for n in controller.output_names] + [str(out["status"])])  # fmt: skip
    target = Path(csv_out)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(out_header)
            writer.writerows(out_rows)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return {"ticks": len(out_rows), "flagged": flagged, "output": str(target)}


def _fmt(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else str(value)
