"""Python wrapper of the generated hiab033_motor_slew controller (vdc-compose 0.1.0).

    from hiab033_motor_slew import load
    controller = load()
    outputs = controller.step(sensors={...}, references={...})

Standalone: needs the standard library (ctypes) and numpy only, not vdc-compose. It
loads ``libhiab033_motor_slew.so`` of this folder when that is newer than every source here
and has the layout of the precision asked for (``make``), else compiles this folder's C
sources with the system C compiler (``CC``, else cc, gcc or clang) into a cache keyed by
their hash (``VDC_COMPOSE_CACHE``, else ``~/.cache/vdc-compose``).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import struct
import subprocess
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PREFIX = "hiab033_motor_slew"
FLAGS = ("-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC", "-shared")


class CompileError(RuntimeError):
    """The system C compiler is missing or rejected the sources."""


class GeneratedFolderError(ValueError):
    """The folder's manifest and its C code disagree (a stale or edited folder)."""


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if not cc:
        raise CompileError("no C compiler found: install gcc or clang, or set CC")
    return cc


def _cache_dir() -> Path:
    root = os.environ.get("VDC_COMPOSE_CACHE")
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "vdc-compose"


def _prebuilt(sources: list[str]) -> Path | None:
    """``lib<prefix>.so`` of this folder, if it is newer than every source and header."""
    library = HERE / f"lib{PREFIX}.so"
    if not library.is_file():
        return None
    newest = max(p.stat().st_mtime for p in [*HERE.glob("*.h"), *(HERE / s for s in sources)])
    return library if library.stat().st_mtime >= newest else None


def build_library(sources: list[str], real: str) -> Path:
    """Compile this folder's ``sources`` into a cached shared library and return its path."""
    if real not in ("double", "float"):
        raise ValueError("real must be 'double' or 'float'")
    cc = _compiler()
    flags = (*FLAGS, f"-DVDC_REAL={real}", *(("-DVDC_FLOAT_MATH",) if real == "float" else ()))
    digest = hashlib.sha256(f"{cc} {' '.join(flags)}".encode())
    for path in sorted(HERE.glob("*.h")) + [HERE / s for s in sources]:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    target = _cache_dir() / f"{PREFIX}-standalone-{real}-{digest.hexdigest()[:24]}.so"
    if target.exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        out = Path(tmp) / target.name
        cmd = [cc, *flags, "-I", str(HERE), *[str(HERE / s) for s in sources], "-o", str(out), "-lm"]
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            raise CompileError(f"compiling {HERE} failed:\n{result.stderr.strip()}")
        os.replace(out, target)  # atomic: concurrent builders agree on the result
    return target


def _signal_struct(name: str, fields: list[str], real, with_status: bool):
    members = [(f, real) for f in fields]
    if with_status:
        members.append(("status", ctypes.c_uint32))
    return type(name, (ctypes.Structure,), {"_fields_": members})


class Controller:
    """The hiab033_motor_slew controller compiled and loaded; ``step`` takes and returns dicts."""

    def __init__(self, real: str = "double"):
        self.folder = HERE
        self.manifest = json.loads((HERE / "manifest.json").read_text())
        self.prefix = PREFIX
        self.real = real
        self._real = ctypes.c_double if real == "double" else ctypes.c_float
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
            raise GeneratedFolderError(f"{HERE}: unexpected padding in the outputs struct")
        self._Params = self._params_struct()
        sources = self.manifest["sources"]
        prebuilt = _prebuilt(sources)
        self.library_path = prebuilt if prebuilt and self._layout_matches(prebuilt) else build_library(sources, real)
        self._lib = ctypes.CDLL(str(self.library_path))
        if not self._layout_matches(self.library_path):
            raise GeneratedFolderError(f"{HERE}: manifest and C parameter layout disagree")
        self._step = getattr(self._lib, f"{PREFIX}_step")
        self._step.restype = ctypes.c_uint32
        self._init = getattr(self._lib, f"{PREFIX}_init")
        self._init.restype = ctypes.c_int
        self.status_bits = {b["name"]: 1 << b["bit"] for b in self.manifest["status_bits"]}
        self.params = self.default_params()
        self._state = ctypes.create_string_buffer(self._sizeof(self._lib, "state"))
        self.reset()

    # -- layout ---------------------------------------------------------------------
    def _params_struct(self):
        groups: dict[str, list] = {}
        for p in self.manifest["parameters"]:
            ctype = self._real * p["size"] if p["size"] > 1 else self._real
            groups.setdefault(p["subsystem"], []).append((p["field"], ctype))
        members = [
            (subsystem, type(f"{subsystem}_params", (ctypes.Structure,), {"_fields_": fields}))
            for subsystem, fields in groups.items()
        ]
        return type("Params", (ctypes.Structure,), {"_fields_": members})

    @staticmethod
    def _sizeof(lib, what: str) -> int:
        fn = getattr(lib, f"{PREFIX}_sizeof_{what}")
        fn.restype = ctypes.c_ulong
        return int(fn())

    def _layout_matches(self, library: Path) -> bool:
        """The library's parameter struct has the size of this precision's layout."""
        return self._sizeof(ctypes.CDLL(str(library)), "params") == ctypes.sizeof(self._Params)

    # -- parameters -----------------------------------------------------------------
    def default_params(self):
        """A copy of the generated ``<prefix>_default_params``."""
        return self._Params.from_buffer_copy(self._Params.in_dll(self._lib, f"{PREFIX}_default_params"))

    def get_param(self, name: str):
        subsystem, field = name.split(".", 1)
        value = getattr(getattr(self.params, subsystem), field)
        return np.array(value[:]) if hasattr(value, "__len__") else float(value)

    def set_param(self, name: str, value) -> None:
        """Change a run-time parameter (``subsystem.field``); call ``reset`` to re-init."""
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
        self._step(self._state, ctypes.byref(self.params), ctypes.byref(s), ctypes.byref(r), ctypes.byref(out))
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
        self._step(self._state, ctypes.byref(self.params), ctypes.byref(s), ctypes.byref(r), ctypes.byref(out))
        values = np.array(struct.unpack_from(self._output_format, out))
        return values, int(out.status)


def load(real: str = "double") -> Controller:
    """A fresh hiab033_motor_slew controller instance with default parameters."""
    return Controller(real=real)
