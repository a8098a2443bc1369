"""``Controller``: one instance of a generated controller, stepped from Python by name.

The ctypes structures are built from ``manifest.json`` in the same field order as the
generated header, so Python and C agree on the layout by construction; a size check
against ``<prefix>_sizeof_*`` guards against a stale folder.
"""

from __future__ import annotations

import ctypes
import json
import struct
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from vdc_compose.runtime.build import CompileError, build_shared_library

__all__ = ["CompileError", "Controller", "GeneratedFolderError"]


class GeneratedFolderError(ValueError):
    """The folder is not a generated controller (no or unreadable manifest)."""


def read_manifest(folder: Path) -> dict:
    path = Path(folder) / "manifest.json"
    if not path.is_file():
        raise GeneratedFolderError(
            f"{folder}: not a generated controller folder (no manifest.json); "
            "run `vdc-compose compose VARIANT.yaml` first"
        )
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise GeneratedFolderError(f"{path}: manifest is not valid JSON ({exc})") from None


def _signal_struct(name: str, fields: list[str], real, with_status: bool):
    members = [(f, real) for f in fields]
    if with_status:
        members.append(("status", ctypes.c_uint32))
    return type(name, (ctypes.Structure,), {"_fields_": members})


class Controller:
    """A generated controller compiled and loaded; ``step`` takes and returns dicts."""

    def __init__(self, folder: str | Path, real: str = "double"):
        self.folder = Path(folder).resolve()
        self.manifest = read_manifest(self.folder)
        self.prefix = self.manifest["prefix"]
        self.real = real
        self._real = ctypes.c_double if real == "double" else ctypes.c_float
        self.library_path = build_shared_library(self.folder, self.manifest["sources"], real)
        self._lib = ctypes.CDLL(str(self.library_path))
        inputs = self.manifest["inputs"]
        self.sensor_names = [s["name"] for s in inputs if s["kind"] == "sensor"]
        self.reference_names = [s["name"] for s in inputs if s["kind"] == "reference"]
        self.output_names = [s["name"] for s in self.manifest["outputs"] if s["kind"] != "status"]
        self.units = {s["name"]: s["unit"] for s in (*inputs, *self.manifest["outputs"])}
        cname = {s["name"]: s["c_field"] for s in (*inputs, *self.manifest["outputs"])}
        self._cname = cname
        self._Sensors = _signal_struct("Sensors", [cname[n] for n in self.sensor_names], self._real, False)
        self._References = _signal_struct("References", [cname[n] for n in self.reference_names], self._real, False)
        self._Outputs = _signal_struct("Outputs", [cname[n] for n in self.output_names], self._real, True)
        self._output_format = f"={len(self.output_names)}{'d' if real == 'double' else 'f'}"
        if self._Outputs.status.offset != struct.calcsize(self._output_format):
            raise GeneratedFolderError(f"{self.folder}: unexpected padding in the outputs struct")
        self._Params = self._params_struct()
        self._check_sizes()
        self._step = getattr(self._lib, f"{self.prefix}_step")
        self._step.restype = ctypes.c_uint32
        self._init = getattr(self._lib, f"{self.prefix}_init")
        self._init.restype = ctypes.c_int
        self.status_bits = {b["name"]: 1 << b["bit"] for b in self.manifest["status_bits"]}
        self.params = self.default_params()
        self._state = ctypes.create_string_buffer(self._sizeof("state"))
        self.reset()

    # -- layout ---------------------------------------------------------------------
    def _params_struct(self):
        groups: dict[str, list] = {}
        for p in self.manifest["parameters"]:
            ctype = self._real * p["size"] if p["size"] > 1 else self._real
            groups.setdefault(p["subsystem"], []).append((p["field"], ctype))
        members = []
        for subsystem, fields in groups.items():
            members.append((subsystem, type(f"{subsystem}_params", (ctypes.Structure,), {"_fields_": fields})))
        return type("Params", (ctypes.Structure,), {"_fields_": members})

    def _sizeof(self, what: str) -> int:
        fn = getattr(self._lib, f"{self.prefix}_sizeof_{what}")
        fn.restype = ctypes.c_ulong
        return int(fn())

    def _check_sizes(self) -> None:
        if self._sizeof("params") != ctypes.sizeof(self._Params):
            raise GeneratedFolderError(f"{self.folder}: manifest and C parameter layout disagree")

    # -- parameters -----------------------------------------------------------------
    def default_params(self):
        """A copy of the generated ``<prefix>_default_params``."""
        return self._Params.from_buffer_copy(self._Params.in_dll(self._lib, f"{self.prefix}_default_params"))

    def get_param(self, name: str):
        subsystem, field = name.split(".", 1)
        value = getattr(getattr(self.params, subsystem), field)
        return np.array(value[:]) if hasattr(value, "__len__") else float(value)

    def set_param(self, name: str, value) -> None:
        """Change a run-time parameter (``lift_boom.theta``); call ``reset`` to re-init."""
        try:
            subsystem, field = name.split(".", 1)
            group = getattr(self.params, subsystem)
            current = getattr(group, field)
        except (ValueError, AttributeError):
            raise KeyError(f"unknown parameter '{name}'") from None
        if hasattr(current, "__len__"):
            values = np.asarray(value, dtype=float).ravel()
            if values.size != len(current):
                raise ValueError(f"{name} has {len(current)} elements, got {values.size}")
            for i, v in enumerate(values):
                current[i] = v
        else:
            setattr(group, field, float(value))

    def reset(self) -> int:
        """(Re-)initialise the state from the current parameters; returns init's code."""
        return int(self._init(ctypes.byref(self.params), self._state))

    # -- stepping -------------------------------------------------------------------
    @staticmethod
    def _fill(struct_type, names: list[str], values: Mapping[str, float], what: str):
        """The C struct of ``values`` (fields in manifest order, like ``names``)."""
        try:
            ordered = [float(values[n]) for n in names]
        except KeyError:
            ordered = None
        if ordered is None or len(values) != len(names):
            unknown = set(values) - set(names)
            if unknown:
                raise KeyError(f"unknown {what} signal(s): {', '.join(sorted(unknown))}")
            missing = [n for n in names if n not in values]
            raise KeyError(f"missing {what} signal(s): {', '.join(missing)}")
        return struct_type(*ordered)

    def step(self, sensors: Mapping[str, float], references: Mapping[str, float]) -> dict:
        """One control period; returns every output by signal name, plus ``status``."""
        s = self._fill(self._Sensors, self.sensor_names, sensors, "sensor")
        r = self._fill(self._References, self.reference_names, references, "reference")
        out = self._Outputs()
        self._step(self._state, ctypes.byref(self.params), ctypes.byref(s), ctypes.byref(r),
                   ctypes.byref(out))  # fmt: skip
        # the outputs are n reals followed by the status word: one unpack, not n getattr
        result = dict(zip(self.output_names, struct.unpack_from(self._output_format, out)))
        result["status"] = int(out.status)
        return result

    def status_names(self, status: int) -> list[str]:
        return [name for name, bit in self.status_bits.items() if status & bit]

    def step_raw(self, sensors: np.ndarray, references: np.ndarray) -> tuple[np.ndarray, int]:
        """Fast path: arrays in manifest order in, outputs array and status out."""
        s = self._Sensors(*[float(v) for v in sensors])
        r = self._References(*[float(v) for v in references])
        out = self._Outputs()
        self._step(self._state, ctypes.byref(self.params), ctypes.byref(s), ctypes.byref(r),
                   ctypes.byref(out))  # fmt: skip
        values = np.array([getattr(out, self._cname[n]) for n in self.output_names])
        return values, int(out.status)
