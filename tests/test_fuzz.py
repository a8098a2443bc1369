"""Coverage-guided fuzzing of the generated step (libFuzzer + ASan + UBSan, tests/fuzz/).

A short run per variant must end with zero findings; the harness must find planted faults
in a sabotaged copy of the flagship folder (a valve command no longer clamped, an estimate
no longer projected onto its upper bound), so a clean run means something. The long run
and its figures are in the README ("Fuzzing").
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fuzz import harness
from toolchains import missing, require_tool

REPO = Path(__file__).resolve().parents[1]
GENERATED = REPO / "generated"
# (variant, precision, seconds): the flagship, the redundant Cartesian arm (pseudo-inverse,
# prismatic joint) and the backlash inverse (its own adaptation inside a reference law).
# The linear P-V law (no estimates, no valve inverse) is fuzzed too: its clamp once turned a
# NaN gain into a full valve command (issue 11).
# the default run: the flagship and the linear law (the sanitizer build is most of a run's time;
# the telescope and backlash folders moved to the slow set with the others)
SHORT_RUNS = [("hiab033_arm", "double", 15), ("hsea_1dof_linear", "double", 5)]
# The linear law is one small kernel (no estimates, no valve inverse): 183 edges after 40 s.
MIN_EDGES = {"hsea_1dof_linear": 120}
SHIPPED = sorted(p.parent.name for p in GENERATED.glob("*/manifest.json"))
# every shipped folder, 20 s each (docs/fuzzing.md has the per-folder figures)
SLOW_RUNS = [("hiab033_floating", "double", 30), ("hiab033_arm", "float", 30)] + [
    (variant, "double", 20) for variant in SHIPPED if variant not in {v for v, _, _ in SHORT_RUNS}
]


def _require_libfuzzer(tmp_path: Path) -> None:
    """clang must be there and link -fsanitize=fuzzer (libclang-rt-14-dev on Debian 12)."""
    cc = require_tool("clang", "clang")
    probe = tmp_path / "probe.c"
    probe.write_text("#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n)"
                     " { (void)d; (void)n; return 0; }\n")  # fmt: skip
    built = subprocess.run([cc, "-fsanitize=fuzzer", str(probe), "-o", str(tmp_path / "probe")], capture_output=True)
    if built.returncode != 0:
        missing("libFuzzer runtime for clang", "Debian package libclang-rt-14-dev")


def _fuzz(folder: Path, workdir: Path, real: str, seconds: int) -> harness.FuzzRun:
    exe = harness.build(folder, workdir, real, harness.variant_file(REPO, folder.name))
    return harness.run(exe, workdir, seconds)


def _report(label: str, outcome: harness.FuzzRun) -> None:
    print(f"\n{label}: {outcome.executions} executions in {outcome.seconds:.0f} s ({outcome.exec_per_second}/s), "
          f"coverage {outcome.coverage} edges, {outcome.features} features, corpus {outcome.corpus_size}, "
          f"findings {outcome.findings}")  # fmt: skip


def _check_clean(variant: str, real: str, seconds: int, tmp_path: Path) -> None:
    _require_libfuzzer(tmp_path)
    outcome = _fuzz(GENERATED / variant, tmp_path / "work", real, seconds)
    _report(f"{variant} ({real})", outcome)
    assert outcome.findings == 0, f"fuzzer finding on {variant} ({real}):\n{outcome.log[-6000:]}"
    assert outcome.executions >= 50, f"only {outcome.executions} executions: did the fuzzer run?"
    least = MIN_EDGES.get(variant, 500)
    assert outcome.coverage > least, f"coverage {outcome.coverage} edges: is the step reached at all?"


@pytest.mark.parametrize(("variant", "real", "seconds"), SHORT_RUNS, ids=[f"{v}-{r}" for v, r, _ in SHORT_RUNS])
def test_short_fuzz_run_has_no_findings(variant, real, seconds, tmp_path):
    _check_clean(variant, real, seconds, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize(("variant", "real", "seconds"), SLOW_RUNS, ids=[f"{v}-{r}" for v, r, _ in SLOW_RUNS])
def test_longer_fuzz_run_has_no_findings(variant, real, seconds, tmp_path):
    _check_clean(variant, real, seconds, tmp_path)


# ---------------------------------------------------------------------------------------
# the harness is live: planted faults in a copy of the flagship folder are found
# ---------------------------------------------------------------------------------------
def _sabotaged_copy(tmp_path: Path, file: str, after: str, pattern: str, replacement: str) -> Path:
    """A copy of the flagship folder with the first match of ``pattern`` after ``after`` replaced."""
    folder = tmp_path / "hiab033_arm"
    shutil.copytree(GENERATED / "hiab033_arm", folder, ignore=shutil.ignore_patterns("bench"))
    path = folder / file
    text = path.read_text()
    at = text.index(after)
    tail, count = re.subn(pattern, replacement, text[at:], count=1)
    assert count == 1, f"the sabotage pattern is not in {file} after {after!r}: the generated code changed shape"
    path.write_text(text[:at] + tail)
    return folder


def _expect_finding(folder: Path, tmp_path: Path, message: str) -> None:
    _require_libfuzzer(tmp_path)
    outcome = harness.run(harness.build(folder, tmp_path / "work", "double", harness.variant_file(REPO, folder.name)),
                          tmp_path / "work", 60)  # fmt: skip
    _report(f"sabotaged {folder.name}", outcome)
    assert outcome.findings >= 1, f"the planted fault was not found in {outcome.executions} executions"
    assert "CONTRACT VIOLATION" in outcome.log and message in outcome.log, outcome.log[-4000:]
    assert list((tmp_path / "work").glob("crash-*")), "no reproducer written"


def test_fuzzer_finds_an_unclamped_valve_command(tmp_path):
    """The lift cylinder's control kernel returns its valve command without the [-1, 1] clamp."""
    # The step runs the copy of the kernel that reads the joint's sin/cos (<prefix>_folded.c,
    # codegen/trigonometry.py); adaptation.clamp is x < -1 ? -1 : (1 < x ? 1 : x), written as
    # two C selects (codegen/selects.py). The sabotage returns the raw command x instead.
    manifest = json.loads((GENERATED / "hiab033_arm" / "manifest.json").read_text())
    kernel = next(f["name"] for f in manifest["shared_trig_kernels"]
                  if f["specialises"] == "hiab033_arm_lift_cylinder_control")  # fmt: skip
    clamp = r"  (a\d+)=-1\.;\n  (a\d+)=\((a\d+)<(a\d+)\?\3:\4\);\n  (a\d+)=\(\4<\1\?\1:\2\);\n  res\[0\]\[0\]=\5;"
    folder = _sabotaged_copy(tmp_path, "hiab033_arm_folded.c", f"/* {kernel}:", clamp, r"  res[0][0]=\4;")
    _expect_finding(folder, tmp_path, "valve command outside [-1, 1]")


def test_fuzzer_finds_an_estimate_past_its_bound(tmp_path):
    """The actuators' friction adaptation drops the upper projection bound of its first element."""
    # While friction adapts, the step runs each cylinder's control kernel fused with its
    # friction update (<prefix>_folded.c, codegen/fusion.py), the two cylinders from one copy
    # (manifest: step_runs_code_of); the fault goes where the step runs.
    manifest = json.loads((GENERATED / "hiab033_arm" / "manifest.json").read_text())
    fused = {f["name"]: f for f in manifest["fused_kernels"]}
    name = next(n for n, f in fused.items() if f["fuses"][1] == "hiab033_arm_tilt_cylinder_adapt_friction")
    kernel = fused[name]["step_runs_code_of"] or name
    # the first friction element (the result theta_next, its index read from the kernel's
    # signature comment): "1 < x ? hi : x" made x, no upper bound
    text = (GENERATED / "hiab033_arm" / "hiab033_arm_folded.c").read_text()
    signature = re.search(rf"/\* {re.escape(kernel)}:\(.*?\)->\((.*?)\) \*/", text).group(1)
    result = [r.split("[")[0] for r in signature.split(",")].index("theta_next")
    upper = (r"  (a\d+)=\((a\d+)<(a\d+)\?\2:\3\);\n(  (a\d+)=\(\3<(a\d+)\?\6:\1\);\n  res\["
             + str(result) + r"\]\[0\]=\5;)")
    folder = _sabotaged_copy(tmp_path, "hiab033_arm_folded.c", f"/* {kernel}:", upper, r"  \1=\3;\n\4")
    # The step's own commit check (an estimate outside its bounds restarts the state) would
    # catch the fault before the outputs: drop it too, so that the harness must.
    step = folder / "hiab033_arm.c"
    # (the check is "!(!(adapting) || (every element within its bounds))", adapting read from
    # the slot the switch block sets: adapting made false)
    source = step.read_text()
    slots = re.findall(r"if \(p->\w+\.friction_adapt > HIAB033_ARM_HALF\) \{\n    if \(!s->glue\.adapting\[(\d+)\]\)",
                       source)  # fmt: skip
    text, count = re.subn(r"!\(s->glue\.adapting\[(?:" + "|".join(slots) + r")\]\) \|\|", "1 ||", source)
    assert count == 3, "the commit check of the friction estimates changed shape"
    step.write_text(text)
    _expect_finding(folder, tmp_path, ".coulomb_positive")


def test_harness_renders_for_every_shipped_variant():
    """Every generated folder has a harness: its inputs, valves and estimates are all known."""
    assert "hsea_1dof_linear" in SHIPPED
    for folder in (GENERATED / name for name in SHIPPED):
        manifest = json.loads((folder / "manifest.json").read_text())
        source = harness.render(folder, harness.variant_file(REPO, folder.name))
        assert f"#define N_INPUTS {len(manifest['inputs'])}" in source
        assert source.count('"u.') == sum(o["name"].startswith("u.") for o in manifest["outputs"])


# ---------------------------------------------------------------------------------------
# the harness's finding, fixed in the generators (README "Fuzzing"): a NaN inside the valve
# inverse used to be clamped to -1 with no status bit; a non-positive stroke passed init
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "value", "reinit"),
    [("force_gain", math.nan, False), ("valve_coefficients", math.nan, False), ("stroke", -1e19, True)],
    ids=["live-nan-force-gain", "live-nan-valve-coefficients", "init-refuses-negative-stroke"],
)
def test_a_bad_cylinder_parameter_gives_the_safe_state_or_a_flag(name, value, reinit):
    from vdc_compose import Controller

    controller = Controller(GENERATED / "hiab033_arm")
    for valves in ("lift_cylinder.valve_coefficients", "lift_cylinder.valve_coefficients_lower",
                   "lift_cylinder.valve_coefficients_upper"):  # the nominal stays within its bounds (init)
        controller.set_param(valves, controller.get_param(valves) * 1e3)  # commands well inside (-1, 1)
    assert controller.reset() == 0
    sensors = {name: 0.0 for name in controller.sensor_names}
    references = {name: 0.0 for name in controller.reference_names}
    sensors.update({"q.slew": 0.1, "q.lift": 0.3, "q.tilt": -1.0, "p_s": 20e6, "p_t": 0.0})
    for actuator in ("slew_actuator", "lift_cylinder", "tilt_cylinder"):
        sensors[f"p_a.{actuator}"], sensors[f"p_b.{actuator}"] = 8e6, 9e6
    references.update({"q_d.slew": 0.1, "q_d.lift": 0.3, "q_d.tilt": -1.0})
    before = controller.step(sensors, references)
    assert before["status"] == 0 and abs(before["u.lift_cylinder"]) < 0.5
    size = np.size(controller.get_param(f"lift_cylinder.{name}"))
    controller.set_param(f"lift_cylinder.{name}", [value] * size if size > 1 else value)
    if reinit:
        assert controller.reset() != 0, "init must refuse a non-positive stroke"
        after = controller.step(sensors, references)
        assert after["status"] & controller.status_bits["not_initialized"]
        assert all(after[f"u.{a}"] == 0.0 for a in ("slew_actuator", "lift_cylinder", "tilt_cylinder"))
        return
    after = controller.step(sensors, references)
    flagged = controller.status_bits["output_nonfinite"] | controller.status_bits["saturated"]
    assert after["status"] & flagged, f"u = {after['u.lift_cylinder']} with status {after['status']}"


FAKE_FUZZER = """#!{python}
import os, sys, time, pathlib
args = sys.argv[1:]
state = pathlib.Path({state!r})
if not any(a.startswith("-max_total_time") for a in args):  # an artefact run alone
    time.sleep({alone_s})
    sys.exit({alone_rc})
calls = int(state.read_text()) if state.exists() else 0
state.write_text(str(calls + 1))
prefix = next(a.split("=", 1)[1] for a in args if a.startswith("-artifact_prefix="))
if calls == 0:  # the first campaign stops on a wall-clock timeout
    pathlib.Path(prefix + "timeout-abc").write_bytes(b"x")
    print("#100 NEW cov: 10 ft: 20 corp: 3/1b\\nstat::number_of_executed_units: 100")
    sys.exit(70)
print("#250 DONE cov: 12 ft: 25 corp: 4/1b\\nstat::number_of_executed_units: 150")
"""


@pytest.mark.parametrize(("alone_s", "alone_rc", "stall"), [(0.0, 0, True), (3.0, 0, False), (0.0, 1, False)])
def test_a_timeout_that_does_not_reproduce_is_a_stall_and_fuzzing_goes_on(tmp_path, monkeypatch, alone_s, alone_rc,
                                                                            stall):  # fmt: skip
    """A wall-clock timeout whose input runs under the limit alone (a loaded machine starving the
    process) is moved to stalls/ and the campaign continues; one that times out or fails again
    alone stays a finding and ends the run."""
    import sys

    exe = tmp_path / "fake_fuzzer"
    exe.write_text(FAKE_FUZZER.format(python=sys.executable, state=str(tmp_path / "calls"), alone_s=alone_s,
                                      alone_rc=alone_rc))  # fmt: skip
    exe.chmod(0o755)
    monkeypatch.setattr(harness, "TIMEOUT_S", 1)
    monkeypatch.setattr(harness, "write_seeds", lambda corpus: corpus.mkdir(parents=True, exist_ok=True))
    work = tmp_path / "work"
    work.mkdir()
    outcome = harness.run(exe, work, seconds=30)
    if stall:
        assert (outcome.findings, outcome.stalls, outcome.executions) == (0, 1, 250)
        assert (work / "stalls" / "timeout-abc").is_file() and not list(work.glob("timeout-*"))
    else:
        assert (outcome.findings, outcome.stalls, outcome.executions) == (1, 0, 100)
        assert (work / "timeout-abc").is_file()
