"""Benchmark harness: time the generated step beside the generated RNEA, one binary."""

from __future__ import annotations

import json
import subprocess
import tempfile
from pathlib import Path

from vdc_compose.runtime.build import CompileError, compiler
from vdc_compose.runtime.controller import GeneratedFolderError, read_manifest

BENCH_FLAGS = ("-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L")


def run_bench(folder: str | Path, steps: int = 100_000) -> dict:
    folder = Path(folder).resolve()
    manifest = read_manifest(folder)
    prefix = manifest["prefix"]
    bench = folder / "bench"
    if not (bench / "bench_main.c").is_file():
        raise GeneratedFolderError(f"{folder}: no bench/ harness; recompose the variant")
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "bench"
        cmd = [compiler(), *BENCH_FLAGS, "-I", str(folder), "-I", str(bench),
               str(bench / "bench_main.c"), str(bench / f"{prefix}_rnea.c"),
               *[str(folder / s) for s in manifest["sources"]], "-o", str(exe), "-lm"]  # fmt: skip
        built = subprocess.run(cmd, capture_output=True, text=True)
        if built.returncode != 0:
            raise CompileError(f"compiling the bench harness failed:\n{built.stderr.strip()}")
        ran = subprocess.run([str(exe), str(int(steps))], capture_output=True, text=True, timeout=600)
        if ran.returncode != 0:
            raise CompileError(f"the bench harness failed (exit {ran.returncode}): {ran.stderr}")
    result = json.loads(ran.stdout)
    result["compiler_flags"] = " ".join(BENCH_FLAGS)
    return result
