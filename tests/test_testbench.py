"""``compose --testbench SCENARIO``: the self-contained C test bench replays a recorded
closed-loop run through the generated C and compares every output; it must pass in double
and float, and fail (exit 1, naming tick and signal) on a sabotaged recording or controller."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import FLAGSHIP, REPO, VARIANTS

from vdc_compose import pipeline
from vdc_compose.codegen.testbench import TestbenchError, TestbenchRequest

pytest.importorskip("pinocchio")
needs_make = pytest.mark.skipif(shutil.which("make") is None or shutil.which("cc") is None,
                                reason="make and a C compiler are needed")  # fmt: skip

TICKS = 1500  # the hold (1 s) and the start of the move
STRICT = ("-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")


@pytest.fixture(scope="module")
def arm_bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    return pipeline.compose(FLAGSHIP, out, testbench=TestbenchRequest("arm_tracking", TICKS)).target


def build(folder, real="double", extra=()):
    """Compile the bench and the controller sources with the strict flags; path of the binary."""
    manifest = json.loads((folder / "manifest.json").read_text())
    stem = manifest["testbench"]["files"][0][: -len(".c")]
    precision = ["-DVDC_REAL=float", "-DVDC_FLOAT_MATH"] if real == "float" else ["-DVDC_REAL=double"]
    exe = folder / f"bench_{real}"
    cmd = ["cc", *STRICT, *precision, *extra, "-I", str(folder), str(folder / f"{stem}.c"),
           *[str(folder / s) for s in manifest["sources"]], "-o", str(exe), "-lm"]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return exe


def run(exe):
    return subprocess.run([str(exe)], capture_output=True, text=True, timeout=120)


def copy_of(folder, tmp_path):
    target = tmp_path / folder.name
    shutil.copytree(folder, target)
    return target


def test_bench_files_makefile_and_manifest(arm_bench):
    manifest = json.loads((arm_bench / "manifest.json").read_text())
    entry = manifest["testbench"]
    assert entry["scenario"] == "arm_tracking" and entry["ticks"] == TICKS
    assert entry["files"] == ["testbench_arm_tracking.c", "testbench_arm_tracking.h", "testbench_arm_tracking_data.h"]
    assert entry["tolerance"]["relative"] == 1e-5
    assert entry["parameters_changed_from_defaults"] == []  # the vdc run uses the defaults
    for name in entry["files"]:
        assert (arm_bench / name).is_file()
    assert "\ntestbench: $(TESTBENCH_BIN)\n" in (arm_bench / "Makefile").read_text()
    data = (arm_bench / "testbench_arm_tracking_data.h").read_text()
    assert f"#define TB_TICKS {TICKS}L" in data
    assert "malloc" not in (arm_bench / "testbench_arm_tracking.c").read_text()


def test_bench_without_testbench_is_the_plain_folder(arm_bench, arm_generated):
    """Only the bench files, the Makefile target and the manifest entry are added."""
    plain = {p.relative_to(arm_generated).as_posix() for p in arm_generated.rglob("*") if p.is_file()}
    with_bench = {p.relative_to(arm_bench).as_posix() for p in arm_bench.rglob("*") if p.is_file()}
    assert with_bench - plain == {"testbench_arm_tracking.c", "testbench_arm_tracking.h",
                                  "testbench_arm_tracking_data.h"}  # fmt: skip
    for name in plain - {"Makefile", "manifest.json", ".vdc-compose-output.json"}:  # the marker lists the files
        assert (arm_bench / name).read_bytes() == (arm_generated / name).read_bytes(), name
    plain_manifest = json.loads((arm_generated / "manifest.json").read_text())
    bench_manifest = json.loads((arm_bench / "manifest.json").read_text())
    bench_manifest.pop("testbench")
    assert bench_manifest.pop("input_hash") != plain_manifest.pop("input_hash")
    assert bench_manifest == plain_manifest


@needs_make
@pytest.mark.parametrize("real", ["double", "float"])
def test_make_testbench_passes(arm_bench, tmp_path, real):
    folder = copy_of(arm_bench, tmp_path)
    result = subprocess.run(["make", "-s", "testbench", f"VDC_REAL={real}"], cwd=folder, capture_output=True,
                            text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"(hiab033_arm, {real}): {TICKS} recorded ticks" in result.stdout
    assert "\nPASS: " in result.stdout


def expected_table(folder):
    """(lines of the data header, index of tick 0's row of tb_expected, column -> signal)."""
    lines = (folder / "testbench_arm_tracking_data.h").read_text().split("\n")
    start = next(i for i, line in enumerate(lines) if line.startswith("static const VDC_REAL tb_expected")) + 1
    column_lines = lines[next(i for i, line in enumerate(lines) if "tb_column[TB_OUTPUTS]" in line) + 1 :]
    columns = {}
    for line in column_lines:
        match = re.match(r"\s+(-?\d+), /\* (\S+) \*/", line)
        if not match:
            break
        if int(match[1]) >= 0:
            columns[int(match[1])] = match[2]
    return lines, start, columns


def sabotage_expected(folder, tick: int, signal: str, factor: float) -> None:
    lines, start, columns = expected_table(folder)
    column = next(c for c, name in columns.items() if name == signal)
    values = lines[start + tick].strip().rstrip(",").strip("{}").split(", ")
    values[column] = repr(float(values[column]) * factor)
    lines[start + tick] = "  {" + ", ".join(values) + "},"
    (folder / "testbench_arm_tracking_data.h").write_text("\n".join(lines))


def test_sabotaged_expected_output_fails_at_that_tick_and_signal(arm_bench, tmp_path):
    folder = copy_of(arm_bench, tmp_path)
    sabotage_expected(folder, 1200, "f_pr.lift_cylinder", 1 + 2e-5)  # twice the relative tolerance
    result = run(build(folder))
    assert result.returncode == 1, result.stdout
    assert "FAIL at tick 1200: f_pr.lift_cylinder expected" in result.stdout


def test_a_change_within_the_tolerance_passes(arm_bench, tmp_path):
    """The other side of the bound: half the relative tolerance on the same value passes."""
    folder = copy_of(arm_bench, tmp_path)
    sabotage_expected(folder, 1200, "f_pr.lift_cylinder", 1 + 0.5e-5)
    result = run(build(folder))
    assert result.returncode == 0 and "PASS" in result.stdout, result.stdout


def test_sabotaged_controller_fails(arm_bench, tmp_path):
    """A 5e-5 change of one constant of the lift cylinder's triangle (law of cosines), in the
    copy of its control kernel the step runs (<prefix>_folded.c, codegen/trigonometry.py)."""
    folder = copy_of(arm_bench, tmp_path)
    kernel = folder / "hiab033_arm_folded.c"
    text = kernel.read_text()
    start = text.index("/* hiab033_arm_lift_cylinder_control_shared_trig:")
    at = text.index("=2.;", start)
    kernel.write_text(text[:at] + "=2.0001;" + text[at + len("=2.;") :])
    result = run(build(folder))
    assert result.returncode == 1, result.stdout
    assert re.search(r"FAIL at tick \d+: \S+ expected", result.stdout)


def test_bench_api_builds_without_stdio(arm_bench, tmp_path):
    """On a target: -D..._NO_MAIN drops main and printf; only the replay API remains."""
    obj = tmp_path / "bench.o"
    subprocess.run(["cc", *STRICT, "-DHIAB033_ARM_TESTBENCH_ARM_TRACKING_NO_MAIN", "-I", str(arm_bench), "-c",
                    str(arm_bench / "testbench_arm_tracking.c"), "-o", str(obj)], check=True)  # fmt: skip
    symbols = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
    assert " T hiab033_arm_testbench_tick" in symbols and " T hiab033_arm_testbench_run" in symbols
    assert "main" not in symbols.split() and "printf" not in symbols


# float: the flagship's bench runs in both precisions by default; this one's float leg is slow
@pytest.mark.parametrize("real", ["double", pytest.param("float", marks=pytest.mark.slow)])
def test_floating_base_bench_passes(tmp_path, real):
    target = pipeline.compose(VARIANTS / "hiab033_floating.yaml", tmp_path,
                              testbench=TestbenchRequest("floating_base_waves", 150)).target  # fmt: skip
    assert json.loads((target / "manifest.json").read_text())["testbench"]["ticks"] == 150
    result = run(build(target, real))
    assert result.returncode == 0 and "\nPASS" in result.stdout, result.stdout


def test_recording_is_the_scenarios_first_vdc_run(arm_generated, arm_variant):
    """The recorder sees exactly the commands the loop applied in the scenario's 'vdc' run."""
    from conftest import run_shipped_scenario

    from vdc_compose.sim.recording import record_first_controller

    with record_first_controller(10_000) as recording:
        result = run_shipped_scenario("arm_tracking", arm_variant, arm_generated, duration_s=0.05)
    assert recording.recorded == 50
    columns = [recording.output_names.index(f"u.{a}") for a in result.runs["vdc"].actuator_names]
    u = np.array(recording.outputs)[:, columns]
    assert np.array_equal(u, result.runs["vdc"].u)
    assert not np.array_equal(u, result.runs["vdc_mismatch"].u)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "vdc_compose", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True)  # fmt: skip


@pytest.mark.parametrize(
    ("scenario", "message"),
    [("no_such_scenario", "unknown scenario 'no_such_scenario'; scenarios for hiab033_arm: arm_tracking, "
                          "lift_and_slew"),
     ("floating_base_waves", "floating_base_waves.yaml:10: references.tcp_waypoints: the scenario uses a TCP and "
                             "variant 'hiab033_arm' has no Cartesian reference")],
)  # fmt: skip
def test_bad_scenario_is_bad_input_and_writes_nothing(tmp_path, scenario, message):
    result = run_cli("compose", FLAGSHIP, "-o", tmp_path / "out", "--testbench", scenario)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_check_request_resolves_files_and_names():
    """A shipped name or a file resolves to the scenario's name, its file and the file's hash;
    an unknown name lists the scenarios that fit; a file that does not fit names file, line, field."""
    from vdc_compose.scenario import ScenarioError
    from vdc_compose.variant import load_variant

    arm, chain = load_variant(FLAGSHIP), load_variant(VARIANTS / "synthetic" / "chain_06.yaml")
    resolved = pipeline.check_testbench_request(TestbenchRequest("arm_tracking", 10), arm)
    assert resolved.scenario == "arm_tracking" and resolved.source.endswith("arm_tracking.yaml")
    by_file = pipeline.check_testbench_request(TestbenchRequest(resolved.source, 10), arm)
    assert by_file == resolved and len(resolved.digest) == 64
    with pytest.raises(TestbenchError, match="scenarios for hiab033_arm: arm_tracking, lift_and_slew"):
        pipeline.check_testbench_request(TestbenchRequest("x"), arm)
    with pytest.raises(TestbenchError, match="no scenario fits chain_06"):
        pipeline.check_testbench_request(TestbenchRequest("x"), chain)
    with pytest.raises(ScenarioError, match=r"arm_tracking.yaml:\d+: references.joint_waypoints.points\[0\].q.slew"):
        pipeline.check_testbench_request(TestbenchRequest("arm_tracking"), chain)
    with pytest.raises(TestbenchError, match="at least 1"):
        pipeline.check_testbench_request(TestbenchRequest("arm_tracking", 0), arm)


@pytest.mark.skipif(shutil.which("aarch64-linux-gnu-gcc") is None or shutil.which("qemu-aarch64-static") is None
                    or shutil.which("make") is None, reason="no aarch64 cross compiler or qemu-user")  # fmt: skip
def test_bench_passes_on_aarch64_under_qemu(arm_bench, tmp_path):
    """The target case: cross-compiled through the Makefile, run by qemu-user, other libm."""
    folder = copy_of(arm_bench, tmp_path)
    result = subprocess.run(["make", "-s", "testbench", "CC=aarch64-linux-gnu-gcc",
                             "TESTBENCH_RUN=qemu-aarch64-static -L /usr/aarch64-linux-gnu"],
                            cwd=folder, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "\nPASS" in result.stdout


def test_recompose_keeps_or_drops_the_bench_by_its_request(arm_bench, tmp_path):
    """The request is part of the input hash: the same request is up to date, none removes the bench."""
    folder = copy_of(arm_bench, tmp_path)
    again = pipeline.compose(FLAGSHIP, tmp_path, testbench=TestbenchRequest("arm_tracking", TICKS))
    assert not again.written
    plain = pipeline.compose(FLAGSHIP, tmp_path)
    assert plain.written and not list(folder.glob("testbench_*"))
    assert "testbench" not in (folder / "Makefile").read_text()
