"""Benchmark harness: time the generated step beside the generated RNEA, one binary."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from vdc_compose.runtime.build import CompileError, compiler
from vdc_compose.runtime.controller import GeneratedFolderError, read_manifest

BENCH_FLAGS = ("-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L")


def _build(folder: Path, exe: Path) -> str:
    """Compile the bench harness of ``folder`` into ``exe``; returns the C prefix."""
    manifest = read_manifest(folder)
    prefix = manifest["prefix"]
    bench = folder / "bench"
    if not (bench / "bench_main.c").is_file():
        raise GeneratedFolderError(f"{folder}: no bench/ harness; recompose the variant")
    cmd = [compiler(), *BENCH_FLAGS, "-I", str(folder), "-I", str(bench),
           str(bench / "bench_main.c"), str(bench / f"{prefix}_rnea.c"),
           *[str(folder / s) for s in manifest["sources"]], "-o", str(exe), "-lm"]  # fmt: skip
    built = subprocess.run(cmd, capture_output=True, text=True)
    if built.returncode != 0:
        raise CompileError(f"compiling the bench harness failed:\n{built.stderr.strip()}")
    return prefix


def _mode(adapt: bool) -> list[str]:
    return ["adapt"] if adapt else ["as_composed"]


def run_bench(folder: str | Path, steps: int = 100_000, adapt: bool = False) -> dict:
    """Wall-clock figures of the step and both RNEAs; ``adapt`` switches every adaptation group on."""
    folder = Path(folder).resolve()
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "bench"
        _build(folder, exe)
        ran = subprocess.run([str(exe), str(int(steps)), *_mode(adapt)], capture_output=True, text=True, timeout=600)
        if ran.returncode != 0:
            raise CompileError(f"the bench harness failed (exit {ran.returncode}): {ran.stderr}")
    result = json.loads(ran.stdout)
    result["compiler_flags"] = " ".join(BENCH_FLAGS)
    result["adaptation"] = "all groups on" if adapt else "as composed"
    return result


def pinocchio_instructions(folder: Path, calls: int = 2000) -> float:
    """Instructions per call of Pinocchio's native C++ ``rnea`` (``pinocchio::impl::rnea``,
    inclusive) on the folder's URDF, counted by callgrind around a Python loop."""
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        raise CompileError("a Pinocchio reference needs Pinocchio (pip install 'vdc-compose[sim]')") from None
    urdf = folder / "bench" / f"{read_manifest(folder)['prefix']}.urdf"
    if not urdf.is_file():
        raise GeneratedFolderError(f"{folder}: no bench/ URDF; recompose the variant")
    valgrind, annotate = shutil.which("valgrind"), shutil.which("callgrind_annotate")
    if valgrind is None or annotate is None:
        raise CompileError("counting instructions needs valgrind (Debian package 'valgrind'), not found on PATH")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        ran = subprocess.run([valgrind, "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-m",
                              "vdc_compose.runtime.pinocchio_rnea", str(urdf), str(calls)],
                             capture_output=True, text=True, timeout=1800)  # fmt: skip
        if ran.returncode != 0:
            raise CompileError(f"the Pinocchio reference failed under valgrind: {ran.stderr[-2000:]}")
        report = subprocess.run([annotate, "--inclusive=yes", "--threshold=100", str(out)],
                                capture_output=True, text=True).stdout  # fmt: skip
    found = re.search(r"^\s*([\d,]+) \([^)]*\)\s+.*? pinocchio::impl::rnea<", report, re.M)
    if found is None:
        raise CompileError("callgrind reported no figure for pinocchio::impl::rnea")
    return int(found.group(1).replace(",", "")) / calls


def count_instructions(folder: str | Path, steps: int = 2000, adapt: bool = False, pinocchio: bool = False) -> dict:
    """Instructions per call of step and of both RNEAs, counted by valgrind's callgrind
    (inclusive of everything they call, libm included): repeatable where wall-clock
    figures on a shared machine are not. The same harness and flags as ``run_bench``."""
    folder = Path(folder).resolve()
    valgrind, annotate = shutil.which("valgrind"), shutil.which("callgrind_annotate")
    if valgrind is None or annotate is None:
        raise CompileError("counting instructions needs valgrind (Debian package 'valgrind'), not found on PATH")
    with tempfile.TemporaryDirectory() as tmp:
        exe, out = Path(tmp) / "bench", Path(tmp) / "callgrind.out"
        prefix = _build(folder, exe)
        ran = subprocess.run([valgrind, "--tool=callgrind", f"--callgrind-out-file={out}", str(exe), str(int(steps)),
                              *_mode(adapt)], capture_output=True, text=True, timeout=1800)  # fmt: skip
        if ran.returncode != 0:
            raise CompileError(f"the bench harness failed under valgrind (exit {ran.returncode}): {ran.stderr[-2000:]}")
        # --threshold=100: list every function, however small (a 1-DOF RNEA is below the default cut)
        report = subprocess.run([annotate, "--inclusive=yes", "--threshold=100", str(out)],
                                capture_output=True, text=True).stdout  # fmt: skip
    # the harness calls each once per step; steps < 1000 are raised to 1000 (bench_main.c)
    calls = max(int(steps), 1000)
    names = {"step": f"{prefix}_step", "rnea_param": f"{prefix}_rnea_param", "rnea": f"{prefix}_rnea"}
    counts = {}
    for key, name in names.items():
        found = re.search(rf"^\s*([\d,]+) \([^)]*\)\s+\S*:{name} ", report, re.M)
        if found is None:
            raise CompileError(f"callgrind reported no figure for {name}")
        counts[key] = int(found.group(1).replace(",", "")) / calls
    figures = {"steps": calls, "instructions_per_call": counts,
               "ratio_step_over_rnea_param": counts["step"] / counts["rnea_param"],
               "ratio_step_over_rnea": counts["step"] / counts["rnea"], "compiler_flags": " ".join(BENCH_FLAGS),
               "adaptation": "all groups on" if adapt else "as composed"}  # fmt: skip
    if pinocchio:
        counts["pinocchio_rnea"] = pinocchio_instructions(folder)
        figures["ratio_step_over_pinocchio_rnea"] = counts["step"] / counts["pinocchio_rnea"]
    return figures
