"""Memory figures in manifest.json: gcc stack usage per function, worst case of step, struct
and CasADi work sizes; and compose without gcc (figures omitted, said so, rest unchanged)."""

from __future__ import annotations

import ctypes
import json
import shutil
import subprocess

import pytest
from conftest import FLAGSHIP

from vdc_compose.codegen import stack_usage
from vdc_compose.codegen.stack_usage import FunctionStack, StackReport, StackUsageError

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")


def manifest_of(folder):
    return json.loads((folder / "manifest.json").read_text())


@needs_gcc
def test_stack_figures_are_present_and_consistent(arm_generated):
    manifest = manifest_of(arm_generated)
    stack = manifest["stack_usage"]
    version = subprocess.run(["gcc", "-dumpfullversion"], capture_output=True, text=True).stdout.strip()
    assert manifest["tools"]["gcc"] == version and stack["compiler"] == f"gcc {version}"
    frames = {f["function"]: f for f in stack["functions"]}
    files = {f["file"] for f in stack["functions"]}
    assert files == set(manifest["sources"]), "every compiled source reports its functions"
    assert all(f["bytes"] > 0 and f["qualifier"] == "static" for f in stack["functions"])
    step = stack["entry_points"]["hiab033_arm_step"]
    assert step["deepest_chain"][0] == "hiab033_arm_step"
    assert step["frame_bytes"] == frames["hiab033_arm_step"]["bytes"]
    assert step["worst_case_bytes"] > step["frame_bytes"] > 0
    # the worst case is the sum of the frames of its chain, and no kernel step calls is deeper
    assert step["worst_case_bytes"] == sum(frames[name]["bytes"] for name in step["deepest_chain"])
    # the step calls the kernels, which may call CasADi's small helpers (casadi_fabs, ...)
    kernels = [k for s in manifest["subsystems"] for k in s["kernels"]]
    # and the glue's own copies in <prefix>_folded.c (folded, shared-trigonometry, fused kernels;
    # a copy identical to an earlier one runs that one's code, written once)
    kernels += [f.get("step_runs_code_of") or f["name"]
                for key in ("folded_kernels", "shared_trig_kernels", "fused_kernels") for f in manifest[key]]  # fmt: skip
    assert step["deepest_chain"][1] in kernels
    assert max(frames[k]["bytes"] for k in kernels) <= step["worst_case_bytes"] - step["frame_bytes"]
    assert step["bounded"] and "sincos" in step["external_calls_not_counted"]
    assert step["worst_case_bytes"] <= 8 * 1024  # the aim (for a 6-DOF arm; this is 3-DOF)


@needs_gcc
def test_step_frame_matches_an_independent_gcc_run(arm_generated, tmp_path):
    """Compile the glue file here, as the Makefile does, and read the .su line ourselves."""
    manifest = manifest_of(arm_generated)
    flags = manifest["stack_usage"]["flags"].split()
    subprocess.run(["gcc", *flags, "-fstack-usage", "-I", str(arm_generated), "-c",
                    str(arm_generated / "hiab033_arm.c"), "-o", str(tmp_path / "glue.o")], check=True)  # fmt: skip
    lines = (tmp_path / "glue.su").read_text().splitlines()
    step = next(line for line in lines if ":hiab033_arm_step\t" in line)
    assert int(step.split("\t")[1]) == manifest["stack_usage"]["entry_points"]["hiab033_arm_step"]["frame_bytes"]


@pytest.mark.parametrize("real", ["double", "float"])
def test_struct_sizes_match_the_compiled_code(arm_generated, real):
    from vdc_compose import Controller

    sizes = manifest_of(arm_generated)["sizes_bytes"][real]
    controller = Controller(arm_generated, real=real)
    assert sizes["state"] == controller._sizeof("state")  # C sizeof, from the library
    assert sizes["params"] == controller._sizeof("params") == ctypes.sizeof(controller._Params)
    assert sizes["sensors"] == ctypes.sizeof(controller._Sensors)
    assert sizes["references"] == ctypes.sizeof(controller._References)
    assert sizes["outputs"] == ctypes.sizeof(controller._Outputs)
    work, sz = sizes["casadi_work"], manifest_of(arm_generated)["work_sizes"]
    real_bytes = 8 if real == "double" else 4
    assert work["w"] == real_bytes * sz["sz_w"] and work["iw"] == 4 * max(sz["sz_iw"], 1)
    assert work["arg"] == ctypes.sizeof(ctypes.c_void_p) * sz["sz_arg"]
    assert work["total"] == work["arg"] + work["res"] + work["iw"] + work["w"] < sizes["state"]


def test_compose_without_gcc_omits_the_stack_figures(arm_generated, tmp_path, monkeypatch):
    from vdc_compose import pipeline

    monkeypatch.setattr(stack_usage, "find_gcc", lambda: None)
    target = pipeline.compose(FLAGSHIP, tmp_path).target
    manifest = manifest_of(target)
    assert manifest["stack_usage"] == {"note": stack_usage.NO_COMPILER}
    assert manifest["tools"]["gcc"] is None
    assert manifest["sizes_bytes"] == manifest_of(arm_generated)["sizes_bytes"]
    with_gcc = manifest_of(arm_generated)
    if with_gcc["tools"]["gcc"] is not None:  # another compiler state, another input hash
        assert manifest["input_hash"] != with_gcc["input_hash"]
    for path in arm_generated.rglob("*"):
        # the manifest differs, and so does the output marker that holds the manifest's hash
        if path.is_file() and path.name not in ("manifest.json", ".vdc-compose-output.json"):
            assert (target / path.relative_to(arm_generated)).read_bytes() == path.read_bytes(), path.name


def _report(frames: dict[str, int], calls: dict[str, tuple[str, ...]], qualifier="static") -> StackReport:
    functions = tuple(FunctionStack("x.c", name, size, qualifier) for name, size in frames.items())
    return StackReport(stack_usage.Compiler("gcc", "0", "t"), functions, calls, {n: i for i, n in enumerate(frames)})


def test_worst_case_follows_the_deepest_chain_not_the_largest_frame():
    report = _report({"step": 100, "wide": 300, "a": 50, "b": 200, "leaf": 10},
                     {"step": ("wide", "a", "sin"), "a": ("b",), "b": ("leaf", "sqrt")})  # fmt: skip
    entry = report.entry_point("step")
    assert (entry.frame_bytes, entry.worst_case_bytes) == (100, 400)  # step + wide; step + a + b + leaf = 360
    assert entry.deepest_chain == ("step", "wide")
    deeper = _report({"step": 100, "wide": 300, "a": 50, "b": 250, "leaf": 10},
                     {"step": ("wide", "a"), "a": ("b",), "b": ("leaf",)})  # fmt: skip
    assert deeper.entry_point("step").deepest_chain == ("step", "a", "b", "leaf")
    assert deeper.entry_point("step").worst_case_bytes == 410
    assert entry.external_calls == ("sin", "sqrt")


def test_recursion_and_dynamic_frames_are_not_called_bounded():
    with pytest.raises(StackUsageError, match="recursion"):
        _report({"step": 10, "a": 10}, {"step": ("a",), "a": ("step",)}).entry_point("step")
    assert not _report({"step": 10}, {}, qualifier="dynamic").entry_point("step").bounded
    assert _report({"step": 10}, {}, qualifier="dynamic,bounded").entry_point("step").bounded


@needs_gcc
def test_a_source_gcc_rejects_is_an_error_not_a_silent_gap():
    sources = {"bad.c": "int f(void) { return undeclared; }\n"}
    with pytest.raises(StackUsageError, match="bad.c"):
        stack_usage.measure(sources, ["bad.c"])
