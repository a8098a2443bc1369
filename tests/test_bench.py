"""``vdc-compose bench`` runs and reports the documented figures (no timing asserted)."""

from __future__ import annotations

import json
import subprocess
import sys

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
