"""Replay a logged CSV of sensor samples through a generated controller.

One row = one 1 ms tick; columns = input signal names (extra columns ignored; a ``time``
or ``t`` column is copied to the output). The file is streamed row by row (memory does not
grow with its length) and read strictly (docs/input-files.md): UTF-8 (a leading BOM is
stripped), every used column once, every row as wide as the header, every cell a plain
decimal number that is finite. Each fault names the row and column. The output is written
to a temporary file beside the target and renamed at the end, with the user's umask.
"""

from __future__ import annotations

import csv
import difflib
import json
import math
import os
import re
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from vdc_compose.runtime.controller import Controller

PASS_THROUGH = ("time", "t")
MAX_LINE_BYTES = 128 * 1024  # a logged row is a few kB; also keeps csv's field limit out of reach
MAX_NUMBER_CHARS = 64  # the longest plain decimal a log writes is ~25 characters
NONFINITE_WORDS = ("nan", "inf", "-inf", "+inf")  # accepted only with allow_nonfinite
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


class ReplayInputError(ValueError):
    """The CSV does not fit the controller's inputs."""


def replay(folder: str | Path, csv_in: str | Path, csv_out: str | Path, real: str = "double",
           allow_nonfinite: bool = False) -> dict:  # fmt: skip
    """Step the controller once per row of ``csv_in``; write outputs and status to ``csv_out``.
    ``allow_nonfinite`` accepts cells spelled nan/inf/-inf (to replay sensor faults)."""
    path = Path(csv_in)
    if not path.is_file():
        raise ReplayInputError(f"{path}: no such file")
    target = Path(csv_out)
    for written in (target, units_path(target)):
        if same_file(written, path):
            raise ReplayInputError(f"{written}: is the input log {path} (the same file); the replay would "
                                   "overwrite it: give another -o")  # fmt: skip
    controller = Controller(folder, real=real)
    target.parent.mkdir(parents=True, exist_ok=True)
    with path.open("rb") as source:
        rows = csv.reader(_decoded_lines(source, path))
        try:
            header = [h.strip() for h in _next_row(rows, path)]
        except StopIteration:
            raise ReplayInputError(f"{path}: the file is empty; expected a header row") from None
        plan = _ReadPlan(controller, header, path, allow_nonfinite)
        with _AtomicOutput(target) as out:
            writer = csv.writer(out)
            writer.writerow(plan.out_header)
            ticks = flagged = 0
            while True:
                try:
                    row = _next_row(rows, path)
                except StopIteration:
                    break
                if not row or all(not cell.strip() for cell in row):
                    continue
                sensors, references, passed = plan.read(row, rows.line_num)
                result = controller.step(sensors, references)
                ticks += 1
                flagged += result["status"] != 0
                writer.writerow(passed + [_fmt(result[n]) for n in controller.output_names] + [str(result["status"])])
    units = units_path(target)
    with _AtomicOutput(units) as out:
        json.dump(column_units(controller, plan.out_header), out, indent=2)
        out.write("\n")
    return {"ticks": ticks, "flagged": flagged, "output": str(target), "units": str(units)}


def same_file(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` name one existing file (through links and relative paths too)."""
    try:
        return a.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def units_path(csv_out: Path) -> Path:
    """The sidecar beside an output CSV that gives each column's unit: ``OUT.csv.units.json``."""
    return csv_out.with_name(csv_out.name + ".units.json")


def column_units(controller: Controller, header: list[str]) -> dict:
    """Each output column in order with its SI unit and description (from the manifest)."""
    described = {s["name"]: s for s in (*controller.manifest["inputs"], *controller.manifest["outputs"])}
    columns = []
    for name in header:
        if name in PASS_THROUGH:
            columns.append({"name": name, "unit": "s", "description": "copied from the input row"})
        else:
            signal = described[name]
            columns.append({"name": name, "unit": signal["unit"], "description": signal.get("description", "")})
    return {"variant": controller.manifest["variant"], "columns": columns}


def column_hints(missing: list[str], header: list[str]) -> str:
    """``; did you mean ...`` for missing signal columns that the header spells otherwise
    (C field names such as ``q_slew`` for ``q.slew``, or a near miss)."""
    present = [h for h in header if h not in missing]
    hints = []
    for name in missing:
        c_name = name.replace(".", "_")
        if c_name in present:
            hints.append(f"'{c_name}' -> '{name}'")
            continue
        close = difflib.get_close_matches(name, present, n=1, cutoff=0.75)
        if close:
            hints.append(f"'{close[0]}' -> '{name}'")
    if not hints:
        return ""
    shown = ", ".join(hints[:6]) + (", ..." if len(hints) > 6 else "")
    return f"; did you mean: {shown}? (columns are signal names with dots, as in manifest.json)"


class _ReadPlan:
    """Which cell feeds which input, checked once against the header."""

    def __init__(self, controller: Controller, header: list[str], path: Path, allow_nonfinite: bool):
        self.path = path
        self.width = len(header)
        self.allow_nonfinite = allow_nonfinite
        self.sensor_names = controller.sensor_names
        self.reference_names = controller.reference_names
        needed = [*controller.sensor_names, *controller.reference_names]
        missing = [n for n in needed if n not in header]
        if missing:
            raise ReplayInputError(
                f"{path}:1: missing required column(s): {', '.join(missing)} "
                f"(the controller needs {len(needed)} input columns, see manifest.json)"
                + column_hints(missing, header)
            )
        used = [*needed, *(c for c in PASS_THROUGH if c in header)]
        for name in used:
            positions = [i + 1 for i, h in enumerate(header) if h == name]
            if len(positions) > 1:
                listed = ", ".join(map(str, positions))
                raise ReplayInputError(f"{path}:1: column '{name}' appears {len(positions)} times (columns "
                                       f"{listed}); each input column must appear once")  # fmt: skip
        self.column = {name: header.index(name) for name in needed}
        self.passed = [header.index(c) for c in PASS_THROUGH if c in header]
        self.out_header = [header[i] for i in self.passed] + controller.output_names + ["status"]

    def read(self, row: list[str], line: int) -> tuple[dict, dict, list[str]]:
        """Sensors, references and pass-through cells of one row (``line`` = its CSV line)."""
        if len(row) != self.width:
            raise ReplayInputError(f"{self.path}:{line}: row has {len(row)} cells, the header has {self.width}; "
                                   "expected one cell per column")  # fmt: skip
        values = {name: self._number(row[index], name, line) for name, index in self.column.items()}
        sensors = {n: values[n] for n in self.sensor_names}
        references = {n: values[n] for n in self.reference_names}
        return sensors, references, [row[i] for i in self.passed]

    def _number(self, cell: str, name: str, line: int) -> float:
        text = cell.strip()
        if self.allow_nonfinite and text.lower() in NONFINITE_WORDS:
            return float(text)
        shown = repr(text) if len(text) <= 40 else f"'{text[:40]}...' ({len(text)} characters)"
        if len(text) > MAX_NUMBER_CHARS or not _NUMBER.fullmatch(text):
            raise ReplayInputError(f"{self.path}:{line}: column '{name}' holds {shown}; expected a plain decimal "
                                   "number such as -1.5e6 (no '_', ',', hex, nan or inf)")  # fmt: skip
        value = float(text)
        if not math.isfinite(value):
            raise ReplayInputError(f"{self.path}:{line}: column '{name}' holds {shown}, which overflows to "
                                   f"{value}; expected a finite number")  # fmt: skip
        return value


def _decoded_lines(source: BinaryIO, path: Path) -> Iterator[str]:
    """The file's lines as text: UTF-8 (a BOM on the first line is dropped), each bounded."""
    for number, raw in enumerate(iter(lambda: source.readline(MAX_LINE_BYTES + 1), b""), start=1):
        if len(raw) > MAX_LINE_BYTES:
            raise ReplayInputError(f"{path}:{number}: line is longer than {MAX_LINE_BYTES // 1024} kB"
                                   f"{_long_cell(raw)}; expected one row of numbers per line")  # fmt: skip
        if number == 1 and raw.startswith(b"\xef\xbb\xbf"):
            raw = raw[3:]
        try:
            yield raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            column = raw[: exc.start].count(b",") + 1
            raise ReplayInputError(f"{path}:{number}: column {column}: byte 0x{raw[exc.start]:02x} is not UTF-8 "
                                   "(saved as latin-1?); expected a UTF-8 file") from None  # fmt: skip


def _long_cell(raw: bytes) -> str:
    cells = raw.split(b",")
    longest = max(range(len(cells)), key=lambda i: len(cells[i]))
    return f" (column {longest + 1} holds {len(cells[longest])}+ bytes)"


def _next_row(rows, path: Path) -> list[str]:
    try:
        return next(rows)
    except csv.Error as exc:
        raise ReplayInputError(f"{path}:{rows.line_num}: not a valid CSV row ({exc})") from None


class _AtomicOutput:
    """A text file written beside ``target`` and renamed over it only on success; created
    with mode 0666 so the user's umask applies (as for any file the user's tools write)."""

    def __init__(self, target: Path):
        self.target = target
        self.temporary = target.parent / f".{target.name}.{secrets.token_hex(6)}.tmp"

    def __enter__(self):
        fd = os.open(self.temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        self.handle = os.fdopen(fd, "w", newline="", encoding="utf-8")
        return self.handle

    def __exit__(self, kind, value, traceback) -> None:
        try:
            self.handle.close()
            if kind is None:
                os.replace(self.temporary, self.target)
        finally:
            if kind is not None or self.temporary.exists():
                self.temporary.unlink(missing_ok=True)


def _fmt(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else str(value)
