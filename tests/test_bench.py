"""``vdc-compose bench`` runs and reports the documented figures (no timing asserted)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import REPO


def test_bench_json_fields(arm_generated):
    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "bench", str(arm_generated), "--json", "--steps", "2000"],
        cwd=REPO, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    for key in ("step_ns", "rnea_ns", "rnea_param_ns"):
        assert set(figures[key]) == {"median", "p99", "max"}
        assert figures[key]["median"] > 0
    assert figures["steps"] == 2000
    assert figures["ratio_median"] > 0 and figures["ratio_median_param"] > 0


def test_bench_refuses_a_folder_without_manifest(tmp_path):
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "bench", str(tmp_path)], cwd=REPO,
                            capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 2 and "manifest.json" in result.stderr


def test_bench_counts_instructions(arm_generated):
    """``bench --instructions``: callgrind counts per call, step above both RNEAs."""
    from toolchains import require_tool

    require_tool("valgrind", "valgrind")
    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "bench", str(arm_generated), "--instructions", "--json",
         "--steps", "1000"],
        cwd=REPO, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    counts = figures["instructions_per_call"]
    assert figures["steps"] == 1000
    assert counts["step"] > counts["rnea_param"] > counts["rnea"] > 100
    assert figures["ratio_step_over_rnea_param"] == counts["step"] / counts["rnea_param"]


def test_instruction_count_needs_valgrind(arm_generated, tmp_path):
    """Without valgrind on PATH: exit 1 and a message naming it, not a traceback."""
    import os
    import shutil

    env = {**os.environ, "PATH": str(tmp_path), "CC": shutil.which("gcc") or shutil.which("cc") or "cc"}
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "bench", str(arm_generated), "--instructions"],
                            cwd=REPO, capture_output=True, text=True, env=env)  # fmt: skip
    assert result.returncode == 1, result.stderr
    assert "valgrind" in result.stderr and "Traceback" not in result.stderr


SHIPPED_FOLDERS = sorted(p.parent.name for p in (REPO / "generated").glob("*/manifest.json")
                         if not p.parent.name.startswith("chain_"))  # fmt: skip


# the default run builds one folder of each harness case (joint-space, Cartesian, floating
# base, HSEA, linear law); the other joint-space folders are the slow set's
DEFAULT_BENCH = {"hiab033_arm", "hiab033_telescope", "hiab033_floating", "hsea_1dof", "hsea_1dof_linear"}


@pytest.mark.parametrize("name", [n if n in DEFAULT_BENCH else pytest.param(n, marks=pytest.mark.slow)
                                  for n in SHIPPED_FOLDERS])  # fmt: skip
def test_bench_builds_and_runs_on_every_shipped_folder(name):
    """Joint-space, Cartesian, floating-base, HSEA and linear folders alike (the harness fills
    each input by its signal name and takes its RNEA parameters from the variant)."""
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "bench", str(REPO / "generated" / name), "--json",
                             "--steps", "1000"], cwd=REPO, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    assert figures["step_ns"]["median"] > 0 and figures["rnea_param_ns"]["median"] > 0
    # no input the harness fills may put the step into the safe state
    safe = {b["bit"] for b in json.loads((REPO / "generated" / name / "manifest.json").read_text())["status_bits"]
            if b["safe_state"]}  # fmt: skip
    assert not any(figures["status_or"] & (1 << bit) for bit in safe), figures["status_or"]


def _instructions(folder, *extra):
    from toolchains import require_tool

    require_tool("valgrind", "valgrind")
    command = [sys.executable, "-m", "vdc_compose", "bench", str(folder), "--instructions", "--json", "--steps", "1000"]
    result = subprocess.run([*command, *extra], cwd=REPO, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_instructions_of_a_one_joint_rnea_are_found():
    """A 1-DOF RNEA is below callgrind_annotate's default listing threshold."""
    counts = _instructions(REPO / "generated" / "hsea_1dof")["instructions_per_call"]
    assert counts["step"] > counts["rnea_param"] > 0


def test_adaptation_on_costs_instructions(arm_generated):
    off, on = _instructions(arm_generated), _instructions(arm_generated, "--adapt")
    assert off["adaptation"] == "as composed" and on["adaptation"] == "all groups on"
    assert on["instructions_per_call"]["step"] > 1.1 * off["instructions_per_call"]["step"]
    assert on["instructions_per_call"]["rnea_param"] == off["instructions_per_call"]["rnea_param"]


@pytest.mark.slow
def test_native_pinocchio_rnea_is_counted(arm_generated):
    """Pinocchio's C++ rnea on the folder's URDF (about 2 900 instructions for the flagship)."""
    pytest.importorskip("pinocchio")
    figures = _instructions(arm_generated, "--pinocchio")
    native = figures["instructions_per_call"]["pinocchio_rnea"]
    assert 500 < native < 20_000
    assert figures["ratio_step_over_pinocchio_rnea"] == figures["instructions_per_call"]["step"] / native
