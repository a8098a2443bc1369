"""The generated step under AddressSanitizer and UndefinedBehaviorSanitizer.

A C driver reads input rows (sensors, references) from stdin and steps the controller;
rows are hostile values (NaN, inf, huge, pressures outside the rails, positions past the
end stops) and a closed-loop trace. Any sanitizer finding aborts the run. The driver
also checks every valve command is finite and within [-1, 1].
"""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

HOSTILE = [np.nan, np.inf, -np.inf, 1e300, -1e300, 1e-310, 0.0, -1.0e7, 3.0e7]


def driver_source(manifest) -> str:
    prefix = manifest["prefix"]
    sensors = [s["c_field"] for s in manifest["inputs"] if s["kind"] == "sensor"]
    references = [s["c_field"] for s in manifest["inputs"] if s["kind"] == "reference"]
    valves = [s["c_field"] for s in manifest["outputs"] if s["name"].startswith("u.")]
    outputs = [s["c_field"] for s in manifest["outputs"] if s["kind"] == "output"]
    n = len(sensors) + len(references)
    lines = [f'#include "{prefix}.h"', "#include <math.h>", "#include <stdio.h>", "",
             "int main(void) {", f"  {prefix}_params_t p = {prefix}_default_params;",
             f"  static {prefix}_state_t s;", f"  {prefix}_sensors_t in;", f"  {prefix}_references_t ref;",
             f"  {prefix}_outputs_t out;", f"  double row[{n}];", "  long rows = 0;",
             f"  if ({prefix}_init(&p, &s) != 0) return 3;",
             f"  while (fread(row, sizeof(double), {n}, stdin) == {n}) {{"]  # fmt: skip
    for i, name in enumerate(sensors):
        lines.append(f"    in.{name} = row[{i}];")
    for i, name in enumerate(references):
        lines.append(f"    ref.{name} = row[{len(sensors) + i}];")
    lines.append(f"    {prefix}_step(&s, &p, &in, &ref, &out);")
    for name in valves:
        check = f"!(out.{name} >= -1.0 && out.{name} <= 1.0)"
        lines.append(f'    if ({check}) {{ printf("bad {name} row %ld\\n", rows); return 4; }}')
    for name in outputs:
        lines.append(f"    if (!isfinite(out.{name})) {{ printf(\"nonfinite {name} row %ld\\n\", rows); return 5; }}")
    lines += ["    ++rows;", "  }", '  printf("%ld rows\\n", rows);', "  return 0;", "}"]
    return "\n".join(lines) + "\n"


def nominal_row(manifest, rng):
    values = []
    for s in manifest["inputs"]:
        name = s["name"]
        if name.startswith(("p_a.", "p_b.")):
            values.append(rng.uniform(1e6, 19e6))
        elif name == "p_s":
            values.append(20e6)
        elif name == "p_t":
            values.append(0.0)
        elif name.startswith(("q.", "q_d.")):
            joint = name.split(".", 1)[1]
            values.append({"slew": 0.1, "lift": 0.3, "tilt": -1.0}.get(joint, 0.0) + rng.normal(0, 0.05))
        else:
            values.append(rng.normal(0, 0.2))
    return values


@pytest.fixture(scope="module")
def sanitized_driver(arm_generated, tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no gcc or clang for the sanitizer build")
    manifest = json.loads((arm_generated / "manifest.json").read_text())
    build = tmp_path_factory.mktemp("sanitized")
    (build / "driver.c").write_text(driver_source(manifest))
    exe = build / "driver"
    cmd = [cc, "-std=c99", "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
           "-fno-omit-frame-pointer", "-I", str(arm_generated), str(build / "driver.c"),
           *[str(arm_generated / s) for s in manifest["sources"]], "-o", str(exe), "-lm"]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True)
    return exe, manifest


def run_rows(driver, rows):
    data = np.asarray(rows, dtype="<f8").tobytes()
    env = {"ASAN_OPTIONS": "halt_on_error=1:detect_leaks=0", "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"}
    return subprocess.run([str(driver)], input=data, capture_output=True, env=env, timeout=300)


def test_hostile_inputs_have_no_sanitizer_findings(sanitized_driver):
    exe, manifest = sanitized_driver
    rng = np.random.default_rng(12)
    n = len(manifest["inputs"])
    rows = []
    for i in range(n):  # every input alone at every hostile value
        for value in HOSTILE:
            row = nominal_row(manifest, rng)
            row[i] = value
            rows.append(row)
            rows.append(nominal_row(manifest, rng))  # and a valid row after it (recovery)
    for _ in range(2000):  # several hostile values at once
        row = nominal_row(manifest, rng)
        for i in rng.choice(n, size=4, replace=False):
            row[i] = rng.choice(HOSTILE)
        rows.append(row)
    result = run_rows(exe, rows)
    assert result.returncode == 0, (result.stdout + result.stderr).decode()[-2000:]
    assert result.stdout.decode().strip() == f"{len(rows)} rows"


def test_closed_loop_trace_has_no_sanitizer_findings(sanitized_driver, arm_variant):
    """A trace of sensor values from a short closed-loop simulation, replayed."""
    pytest.importorskip("pinocchio")
    from vdc_compose.sim.closed_loop import ProportionalController, run
    from vdc_compose.sim.plant import ArmPlant
    from vdc_compose.sim.trajectories import PointToPoint

    exe, manifest = sanitized_driver
    q0 = np.array([0.0, 0.3, -1.2])
    reference = PointToPoint.through([q0, q0 + [0.2, 0.2, 0.2]], [(0.1, 0.9)])
    trace = run(ArmPlant(arm_variant), ProportionalController([5, 10, 12], [0, 1, 2]), reference, 1.0, q0)
    joints, actuators = trace.joint_names, trace.actuator_names
    rows = []
    for k in range(len(trace.time)):
        values = {"p_s": 20e6, "p_t": 0.0}
        q_d, dq_d, ddq_d = reference(trace.time[k])
        for j, name in enumerate(joints):
            dq = (trace.q[k, j] - trace.q[k - 1, j]) / 1e-3 if k else 0.0
            values.update({f"q.{name}": trace.q[k, j], f"dq.{name}": dq, f"q_d.{name}": q_d[j],
                           f"dq_d.{name}": dq_d[j], f"ddq_d.{name}": ddq_d[j]})  # fmt: skip
        for a, name in enumerate(actuators):
            values[f"p_a.{name}"], values[f"p_b.{name}"] = trace.pressures[k, 2 * a], trace.pressures[k, 2 * a + 1]
        rows.append([values[s["name"]] for s in manifest["inputs"]])
    result = run_rows(exe, rows)
    assert result.returncode == 0, (result.stdout + result.stderr).decode()[-2000:]


def test_the_sanitizer_build_catches_an_out_of_bounds_index(arm_generated, tmp_path):
    """The check is live: a controller writing one past a work array is stopped."""
    cc = shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler")
    manifest = json.loads((arm_generated / "manifest.json").read_text())
    prefix = manifest["prefix"]
    for path in arm_generated.glob("*.[ch]"):
        (tmp_path / path.name).write_bytes(path.read_bytes())
    glue = (tmp_path / f"{prefix}.c").read_text()
    marker = "  s->glue.bound_state = s;\n"  # the end of bind_tables
    assert marker in glue
    size = manifest["work_sizes"]["sz_arg"]
    (tmp_path / f"{prefix}.c").write_text(glue.replace(marker, f"  s->arg[{size}] = 0;\n{marker}", 1))
    (tmp_path / "driver.c").write_text(driver_source(manifest))
    exe = tmp_path / "driver"
    subprocess.run([cc, "-std=c99", "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                    "-I", str(tmp_path), str(tmp_path / "driver.c"),
                    *[str(tmp_path / s) for s in manifest["sources"]], "-o", str(exe), "-lm"],
                   check=True, capture_output=True)  # fmt: skip
    rng = np.random.default_rng(0)
    result = run_rows(exe, [nominal_row(manifest, rng)])
    assert result.returncode != 0
    assert b"out of bounds" in result.stderr or b"ERROR: AddressSanitizer" in result.stderr
