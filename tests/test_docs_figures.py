"""Figures that the docs quote from a manifest are the committed manifest's."""

from __future__ import annotations

import json
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_plc_guide_stack_figures_match_the_manifest():
    text = (REPO / "docs" / "plc.md").read_text()
    found = re.search(r"For `hiab033_arm`: step frame (\d+) bytes, worst case (\d+) bytes", text)
    assert found, "docs/plc.md no longer quotes the flagship's stack figures"
    step = json.loads((REPO / "generated/hiab033_arm/manifest.json").read_text())["stack_usage"]["entry_points"]
    step = step["hiab033_arm_step"]
    assert (int(found.group(1)), int(found.group(2))) == (step["frame_bytes"], step["worst_case_bytes"])


def test_stack_table_matches_the_manifests():
    """docs/generated-folder.md's stack table is the one benchmarks/stack_table.py writes."""
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "stack_table.py"), "--check"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr
