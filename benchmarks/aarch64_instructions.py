"""Instructions per step on AArch64, for a Cortex-A53 estimate: the folder's bench harness
cross-compiled (aarch64-linux-gnu-gcc -O2 -static) and run under qemu-aarch64 with one
instruction per translation block, every executed block logged (``-singlestep -d
exec,nochain``); the count of a run with the call removed is subtracted.

    python benchmarks/aarch64_instructions.py [FOLDER] [--adapt]

At 1.2 GHz and an assumed 1-1.5 instructions per cycle (the A53 is in-order, dual-issue),
instructions / (1.2e9 * IPC) is the step time; the estimate says nothing about caches.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
STEPS = (1000, 2000)  # the harness runs at least 1000 steps


def _driver(bench_main: str, prefix: str, keep: str) -> str:
    """The harness with timing and sorting removed, calling only ``keep`` (step, rnea_param or nothing)."""
    text = bench_main.replace("clock_gettime(CLOCK_MONOTONIC, &t);", "t.tv_sec = 0; t.tv_nsec = 0;")
    text = re.sub(r"^\s*qsort\(.*\);$", "", text, flags=re.M)
    calls = {"step": rf"status_or \|= {prefix}_step\(.*\);", "rnea": rf"{prefix}_rnea\(rnea_arg.*\);",
             "rnea_param": rf"{prefix}_rnea_param\(rnea_arg.*\);"}  # fmt: skip
    for name, pattern in calls.items():
        if name != keep:
            text = re.sub(pattern, "", text)
    return text


def count(folder: Path, adapt: bool = False) -> dict[str, float]:
    """AArch64 instructions per call of the step and of the parametric RNEA."""
    cc = shutil.which("aarch64-linux-gnu-gcc")
    qemu = shutil.which("qemu-aarch64-static") or shutil.which("qemu-aarch64")
    if cc is None or qemu is None:
        raise SystemExit("needs aarch64-linux-gnu-gcc and qemu-aarch64")
    manifest = json.loads((folder / "manifest.json").read_text())
    prefix = manifest["prefix"]
    bench_main = (folder / "bench" / "bench_main.c").read_text()
    totals: dict[str, dict[int, int]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for keep in ("none", "step", "rnea_param"):
            source = Path(tmp) / f"driver_{keep}.c"
            source.write_text(_driver(bench_main, prefix, keep))
            exe = Path(tmp) / f"driver_{keep}"
            subprocess.run([cc, "-O2", "-std=c99", "-static", "-D_POSIX_C_SOURCE=199309L", "-I", str(folder),
                            "-I", str(folder / "bench"), str(source), str(folder / "bench" / f"{prefix}_rnea.c"),
                            *[str(folder / s) for s in manifest["sources"]], "-o", str(exe), "-lm"],
                           check=True)  # fmt: skip
            for steps in STEPS:
                args = [qemu, "-singlestep", "-d", "exec,nochain", str(exe), str(steps)] + (["adapt"] if adapt else [])
                ran = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                assert ran.stderr is not None
                lines = sum(1 for line in ran.stderr if line.startswith(b"Trace"))
                ran.wait()
                totals.setdefault(keep, {})[steps] = lines
    per = {keep: (t[STEPS[1]] - t[STEPS[0]]) / (STEPS[1] - STEPS[0]) for keep, t in totals.items()}
    return {"step": per["step"] - per["none"], "rnea_param": per["rnea_param"] - per["none"]}


def main(argv: list[str]) -> int:
    folders = [Path(a) for a in argv if not a.startswith("--")] or [REPO / "generated" / "hiab033_arm"]
    for folder in folders:
        figures = count(folder, adapt="--adapt" in argv)
        step = figures["step"]
        print(f"{folder.name}: step {step:,.0f} AArch64 instructions, parametric RNEA {figures['rnea_param']:,.0f} "
              f"(ratio {step / figures['rnea_param']:.2f}); Cortex-A53 at 1.2 GHz, IPC 1-1.5: "
              f"{step / 1.2e9 / 1.5 * 1e6:.1f}-{step / 1.2e9 * 1e6:.1f} us")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
