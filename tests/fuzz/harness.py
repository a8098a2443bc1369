"""Coverage-guided fuzzing of a generated step with libFuzzer (clang, Debian's libclang-rt-14-dev).

Renders ``fuzz_step.c.j2`` for one generated folder (from its manifest and its variant's
joint ranges and supply pressure), builds it with ``-fsanitize=fuzzer,address,undefined``
and runs it. The harness is a test artefact: nothing is written into ``generated/``.

Long run (README, "Fuzzing")::

    python tests/fuzz/harness.py generated/hiab033_arm --seconds 600 --workdir /tmp/fuzz-arm

prints the executions, executions per second, coverage and findings; a finding leaves
``crash-*`` in the work folder, replayable with ``<workdir>/fuzz_step <workdir>/crash-*``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import jinja2

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
if str(HERE.parent) not in sys.path:  # tests/ (manifest_signals) when run as a script
    sys.path.insert(0, str(HERE.parent))

from manifest_signals import adaptation_groups, variant_file  # noqa: E402

FUZZ_FLAGS = ("-std=c99", "-g", "-O1", "-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=all",
              "-fno-omit-frame-pointer")  # fmt: skip
SETUP_SWITCHES, SETUP_RATES, SETUP_LINEAR_VALVES = 1, 2, 4


# init's code per per-element requirement (manifest init_codes; a manifest without them
# is the old contract: finite, and > 0 where "positive")
PER_ELEMENT_CODES = {"finite": 0, "> 0": 2, ">= 0": 3, "0 or 1": 4, "-1 or 1": 5, "in [0, 1)": 6}


def operating_point(manifest: dict, variant) -> list[tuple[float, float]]:
    """(nominal, span) per manifest input: mid joint range and half of it, chambers at half
    supply, platform at rest; Cartesian references at the TCP of that pose (from the folder's
    own controller). Unknown input names fail so that a new kind gets a deliberate rule."""
    limits = {link.joint.name: link.joint.limits for link in variant.links if link.joint is not None}
    p_s, p_t = variant.hydraulics.supply_pressure, variant.hydraulics.tank_pressure
    point = []
    for sig in manifest["inputs"]:
        head, _, tail = sig["name"].partition(".")
        lim = limits.get(tail)
        if head in ("q", "q_d") and lim is not None:
            point.append((0.5 * (lim.lower + lim.upper), 0.5 * (lim.upper - lim.lower)))
        elif head in ("dq", "dq_d") and lim is not None:
            point.append((0.0, lim.velocity))
        elif head == "ddq_d" and lim is not None:
            point.append((0.0, 4.0 * lim.velocity))
        elif head in ("p_a", "p_b"):
            point.append((0.5 * (p_s + p_t), 0.5 * (p_s - p_t)))
        elif sig["name"] == "p_s":
            point.append((p_s, 0.25 * p_s))
        elif sig["name"] == "p_t":
            point.append((p_t, 0.05 * p_s))
        elif head in ("v_base", "pose_base"):
            point.append((0.0, 0.5))
        elif head == "dv_base":
            point.append((0.0, 2.0))
        elif head == "x_sp":  # series elastic actuator: spring compression, pretension zone ~ 5 mm
            point.append((0.0, 0.02))
        elif head == "dx_sp":
            point.append((0.0, 0.2))
        elif head in ("x_d", "dx_d", "ddx_d") and tail.startswith("tcp."):
            point.append((0.0, 1.0))  # x_d is set from the controller's TCP below
        else:
            raise ValueError(f"no operating-point rule for input '{sig['name']}': extend operating_point")
    return point


def tcp_at(folder: Path, manifest: dict, point: list[tuple[float, float]]) -> dict[str, float]:
    """``x.tcp.*`` outputs of the folder's controller at the operating point (empty if none)."""
    if not any(o["name"].startswith("x.tcp.") for o in manifest["outputs"]):
        return {}
    from vdc_compose import Controller

    controller = Controller(folder)
    values = {sig["name"]: nominal for sig, (nominal, _) in zip(manifest["inputs"], point)}
    out = controller.step({n: values[n] for n in controller.sensor_names},
                          {n: values[n] for n in controller.reference_names})  # fmt: skip
    return {name: float(value) for name, value in out.items() if name.startswith("x.tcp.")}


def render(folder: Path, variant_path: Path | None = None) -> str:
    """The harness C source for the generated ``folder``."""
    from vdc_compose.variant import load_variant

    folder = Path(folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    variant = load_variant(variant_path or variant_file(REPO, manifest["variant"]))
    point = operating_point(manifest, variant)
    tcp = tcp_at(folder, manifest, point)
    inputs = []
    for sig, (nominal, span) in zip(manifest["inputs"], point):
        if sig["name"].startswith("x_d.tcp."):
            nominal = tcp["x." + sig["name"].split(".", 1)[1]]
        inputs.append({**sig, "nominal": repr(float(nominal)), "span": repr(float(span))})

    params, first_scalar = [], {}
    for array, p in enumerate(manifest["parameters"]):
        first_scalar[(p["subsystem"], p["field"])] = len(params)
        c = f"{p['subsystem']}.{p['field']}"
        # a size-1 parameter is a scalar field in the struct, any other an array
        signs = [r for r in p.get("requires", []) if r in PER_ELEMENT_CODES and r != "finite"] or ["finite"]
        per_element = p.get("element_requires") or signs * p["size"]
        params += [{"c": c if p["size"] == 1 else f"{c}[{k}]", "array": array,
                    "requirement": PER_ELEMENT_CODES[per_element[k]]} for k in range(p["size"])]  # fmt: skip
    # init's other groups (manifest "requires"): rotations, and bounds triples (nominal,
    # lower, upper as scalar indices)
    rotations = [first_scalar[(p["subsystem"], p["field"])] for p in manifest["parameters"]
                 if "rotation matrix" in p.get("requires", [])]  # fmt: skip
    bounds = [(first_scalar[(p["subsystem"], p["field"])] + k,
               first_scalar[(p["subsystem"], f"{p['field']}_lower")] + k,
               first_scalar[(p["subsystem"], f"{p['field']}_upper")] + k)
              for p in manifest["parameters"] for k in range(p["size"])
              if any(r.startswith("in [") and r not in PER_ELEMENT_CODES for r in p.get("requires", []))]  # fmt: skip

    outputs = [o for o in manifest["outputs"] if o["kind"] != "status"]
    out_index = {o["name"]: i for i, o in enumerate(outputs)}
    for o in outputs:
        o["valve"] = o["name"].startswith("u.")
    estimates, switches, rates = [], [], []
    for g in adaptation_groups(manifest):
        switches.append(first_scalar[(g.subsystem, g.switch)])
        rate = first_scalar[(g.subsystem, f"{g.field}_rate_dt")]
        rates += range(rate, rate + g.size)
        for k, name in enumerate(g.outputs):
            estimates.append({"output": out_index[name], "switch": switches[-1],
                              "lower": first_scalar[(g.subsystem, f"{g.field}_lower")] + k,
                              "upper": first_scalar[(g.subsystem, f"{g.field}_upper")] + k})  # fmt: skip
    valves = [first_scalar[(p["subsystem"], p["field"])] + k for p in manifest["parameters"]
              if p["field"] == "valve_coefficients" for k in range(p["size"])]  # fmt: skip
    # A controller without estimates or valve inverse (the linear P-V law) is still fuzzed:
    # every other check applies. One without any valve command has nothing to drive.
    assert any(o["valve"] for o in outputs), "no valve command (u.*) in this manifest: nothing to check"
    bits = {b["name"]: b for b in manifest["status_bits"]}
    template = jinja2.Environment(loader=jinja2.FileSystemLoader(HERE), undefined=jinja2.StrictUndefined,
                                  keep_trailing_newline=True).get_template("fuzz_step.c.j2")  # fmt: skip
    return template.render(
        prefix=manifest["prefix"], header=manifest["header"], inputs=inputs, outputs=outputs, params=params,
        n_arrays=len(manifest["parameters"]), estimates=estimates, rates=rates, switches=switches, valves=valves,
        safe_mask=sum(1 << b["bit"] for b in manifest["status_bits"] if b["safe_state"]),
        known_mask=sum(1 << b["bit"] for b in manifest["status_bits"]),
        not_initialized=1 << bits["not_initialized"]["bit"],
        input_nonfinite=1 << bits["input_nonfinite"]["bit"],
        saturated=1 << bits["saturated"]["bit"],
        restart_mask=sum(1 << bits[n]["bit"] for n in ("output_nonfinite", "state_range") if n in bits),
        rotations=rotations, bounds=bounds,
    )  # fmt: skip


def clang() -> str | None:
    return shutil.which("clang")


def build(
    folder: Path, workdir: Path, real: str = "double", variant_path: Path | None = None, defines: tuple[str, ...] = ()
) -> Path:
    """Render and build the fuzzer for ``folder`` into ``workdir/fuzz_step`` (``defines``: the
    template's opt-in checks, e.g. ``FUZZ_CHECK_SATURATION_FLAG``)."""
    cc = clang()
    if cc is None:
        raise FileNotFoundError("clang not found (Debian packages clang and libclang-rt-14-dev)")
    folder, workdir = Path(folder), Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    manifest = json.loads((folder / "manifest.json").read_text())
    (workdir / "fuzz_step.c").write_text(render(folder, variant_path))
    exe = workdir / "fuzz_step"
    math = ["-DVDC_FLOAT_MATH"] if real == "float" else []
    cmd = [cc, *FUZZ_FLAGS, f"-DVDC_REAL={real}", *math, *[f"-D{d}" for d in defines], "-I", str(folder),
           str(workdir / "fuzz_step.c"),
           *[str(folder / s) for s in manifest["sources"]], "-lm", "-o", str(exe)]  # fmt: skip
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"fuzzer build failed:\n$ {' '.join(cmd)}\n{result.stderr[-4000:]}")
    return exe


def write_seeds(corpus: Path) -> None:
    """A few starting programs: nominal ticks in each setup, a retune, a hostile sample."""
    corpus.mkdir(parents=True, exist_ok=True)
    ticks = bytes([3, 15])
    seeds = {
        "nominal": bytes([0]) + ticks * 4,
        "adapting": bytes([SETUP_SWITCHES | SETUP_RATES]) + ticks * 8,
        "linear_valves": bytes([SETUP_SWITCHES | SETUP_LINEAR_VALVES]) + bytes([1, 0, 0x00, 0x10]) + ticks * 4,
        "nan_then_valid": bytes([SETUP_SWITCHES]) + ticks + bytes([2, 0, 0, 3, 0, 1, 0, 0, 0]) + ticks,
        "retune": bytes([SETUP_SWITCHES]) + ticks + bytes([5, 3, 0, 40, 7]) + ticks,
    }
    for name, data in seeds.items():
        (corpus / name).write_bytes(data)


TIMEOUT_S = 10  # libFuzzer's per-input limit (wall clock)


@dataclass
class FuzzRun:
    executions: int
    exec_per_second: int
    coverage: int
    features: int
    corpus_size: int
    findings: int
    seconds: float
    log: str
    stalls: int = 0  # timeouts that did not reproduce (the machine, not the input; kept in stalls/)


def _one(exe: Path, workdir: Path, seconds: int, seed: int, extra: tuple[str, ...], env: dict) -> tuple[int, str]:
    corpus = workdir / "corpus"
    cmd = [str(exe), f"-max_total_time={seconds}", f"-seed={seed}", "-max_len=4096", f"-timeout={TIMEOUT_S}",
           "-rss_limit_mb=2048", "-print_final_stats=1", f"-artifact_prefix={workdir}/", *extra,
           str(corpus)]  # fmt: skip
    result = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=seconds + 120)
    return result.returncode, result.stdout + result.stderr


def reproduces(
    exe: Path, artefact: Path, timeout_s: int | None = None, tries: int = 3, env: dict | None = None
) -> bool:
    """Whether a timeout input times out again when run alone (``tries`` times, each under
    ``timeout_s``, libFuzzer's limit by default): a wall-clock timeout on a loaded machine can be
    a stall of the process rather than of the input."""
    limit = TIMEOUT_S if timeout_s is None else timeout_s
    for _ in range(tries):
        start = time.monotonic()
        try:
            done = subprocess.run([str(exe), f"-timeout={limit}", str(artefact)], capture_output=True, env=env,
                                  timeout=3 * limit)  # fmt: skip
        except subprocess.TimeoutExpired:
            return True
        if done.returncode != 0 or time.monotonic() - start > limit:
            return True
    return False


def run(exe: Path, workdir: Path, seconds: int, seed: int = 1, extra: tuple[str, ...] = ()) -> FuzzRun:
    """Fuzz for ``seconds`` from a seeded corpus in ``workdir/corpus``; findings go to ``workdir``.

    A timeout whose input runs under the limit every time it is run alone again is a stall of
    the shared machine (libFuzzer's limit is wall clock): it is moved to ``workdir/stalls``,
    counted apart, and fuzzing goes on for the rest of the time. Crashes, out-of-memory and
    timeouts that reproduce are findings and stop the run.
    """
    write_seeds(workdir / "corpus")
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:symbolize=1",
               UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1")  # fmt: skip
    start, logs, executions, stalls, returncode = time.monotonic(), [], 0, 0, 0
    while True:
        left = seconds - int(time.monotonic() - start)
        returncode, log = _one(exe, workdir, max(left, 1), seed + len(logs), extra, env)
        logs.append(log)
        found = re.findall(r"stat::number_of_executed_units:\s*(\d+)", log)
        executions += int(found[-1]) if found else 0
        timeouts = sorted(workdir.glob("timeout-*"))
        others = list(workdir.glob("crash-*")) + list(workdir.glob("oom-*"))
        if returncode == 0 or others or not timeouts or any(reproduces(exe, a, env=env) for a in timeouts):
            break
        (workdir / "stalls").mkdir(exist_ok=True)
        for artefact in timeouts:
            artefact.rename(workdir / "stalls" / artefact.name)
            stalls += 1
        if seconds - (time.monotonic() - start) < 5:
            returncode = 0
            break
    elapsed = time.monotonic() - start
    log = "\n".join(logs)
    progress = re.findall(r"#(\d+)\s+\w+\s+cov: (\d+) ft: (\d+) corp: (\d+)", log)
    _, coverage, features, corpus = (int(x) for x in progress[-1]) if progress else (-1, -1, -1, -1)
    findings = (
        len(list(workdir.glob("crash-*"))) + len(list(workdir.glob("timeout-*"))) + len(list(workdir.glob("oom-*")))
    )
    if returncode != 0 and findings == 0:
        findings = 1  # the fuzzer stopped on something without leaving an artefact
    rate = int(executions / elapsed) if elapsed > 0 else 0
    return FuzzRun(executions, rate, coverage, features, corpus, findings, elapsed, log, stalls)


def coverage(folder: Path, workdir: Path, real: str = "double") -> dict:
    """Source coverage of the generated C by the corpus in ``workdir/corpus`` (llvm-cov)."""
    folder, workdir = Path(folder), Path(workdir)
    manifest = json.loads((folder / "manifest.json").read_text())
    profdata, llvm_cov = shutil.which("llvm-profdata"), shutil.which("llvm-cov")
    if profdata is None or llvm_cov is None:
        raise FileNotFoundError("llvm-profdata/llvm-cov not found (Debian package llvm)")
    exe = workdir / "fuzz_step_coverage"
    math = ["-DVDC_FLOAT_MATH"] if real == "float" else []
    cmd = [clang() or "clang", "-std=c99", "-O0", "-fsanitize=fuzzer", "-fprofile-instr-generate",
           "-fcoverage-mapping", f"-DVDC_REAL={real}", *math, "-I", str(folder), str(workdir / "fuzz_step.c"),
           *[str(folder / s) for s in manifest["sources"]], "-lm", "-o", str(exe)]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True)
    raw = workdir / "coverage.profraw"
    env = dict(os.environ, LLVM_PROFILE_FILE=str(raw))
    subprocess.run([str(exe), "-runs=0", str(workdir / "corpus")], check=True, capture_output=True, env=env)
    merged = workdir / "coverage.profdata"
    subprocess.run([profdata, "merge", "-sparse", str(raw), "-o", str(merged)], check=True)
    export = [llvm_cov, "export", "-summary-only", f"-instr-profile={merged}", str(exe),
              "-ignore-filename-regex=fuzz_step"]  # fmt: skip
    data = json.loads(subprocess.run(export, check=True, capture_output=True, text=True).stdout)["data"][0]
    glue = next(f for f in data["files"] if Path(f["filename"]).name == f"{manifest['prefix']}.c")
    total = data["totals"]
    return {
        "all_sources": {k: total[k]["percent"] for k in ("lines", "branches", "functions")},
        "step_glue": {k: glue["summary"][k]["percent"] for k in ("lines", "branches")},
        "glue_file": Path(glue["filename"]).name,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a generated folder, e.g. generated/hiab033_arm")
    parser.add_argument("--seconds", type=int, default=600)
    parser.add_argument("--real", choices=("double", "float"), default="double")
    parser.add_argument("--workdir", type=Path, default=None, help="build and corpus folder (/tmp/fuzz-<variant>)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--coverage", action="store_true", help="then report llvm-cov coverage of the corpus")
    parser.add_argument("--define", action="append", default=[], help="opt-in check, e.g. FUZZ_CHECK_SATURATION_FLAG")
    args = parser.parse_args(argv)
    workdir = args.workdir or Path("/tmp") / f"fuzz-{args.folder.resolve().name}-{args.real}"
    exe = build(args.folder, workdir, args.real, defines=tuple(args.define))
    outcome = run(exe, workdir, args.seconds, args.seed)
    print(outcome.log[-3000:])
    print(json.dumps({"variant": args.folder.resolve().name, "real": args.real, "seconds": round(outcome.seconds, 1),
                      "executions": outcome.executions, "exec_per_second": outcome.exec_per_second,
                      "coverage_edges": outcome.coverage, "features": outcome.features,
                      "corpus": outcome.corpus_size, "findings": outcome.findings,
                      "stalls_not_reproduced": outcome.stalls}))  # fmt: skip
    if args.coverage:
        print(json.dumps({"coverage_percent": coverage(args.folder, workdir, args.real)}))
    return 0 if outcome.findings == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
