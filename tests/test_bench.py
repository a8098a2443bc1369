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
