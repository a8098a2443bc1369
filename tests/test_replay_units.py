"""``replay`` writes the unit of every output column beside the CSV, in the manifest's order."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FOLDER = REPO / "generated" / "hiab033_arm"


def test_replay_writes_a_units_sidecar_in_manifest_order(tmp_path):
    manifest = json.loads((FOLDER / "manifest.json").read_text())
    inputs = [s["name"] for s in manifest["inputs"]]
    values = {"p_s": "2e7", "p_t": "0"}
    row = [values.get(n, "1e6" if n.startswith("p_") else "0.1") for n in inputs]
    csv_in = tmp_path / "log.csv"
    csv_in.write_text("time," + ",".join(inputs) + "\n" + "0.0," + ",".join(row) + "\n")
    out = tmp_path / "out.csv"
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "replay", str(FOLDER), str(csv_in), "-o", str(out)],
                            capture_output=True, text=True, cwd=REPO)  # fmt: skip
    assert result.returncode == 0, result.stderr
    header = out.read_text().splitlines()[0].split(",")
    sidecar = json.loads((tmp_path / "out.csv.units.json").read_text())
    assert [c["name"] for c in sidecar["columns"]] == header
    assert header[1:] == [s["name"] for s in manifest["outputs"]]  # outputs as the manifest orders them
    units = {c["name"]: c["unit"] for c in sidecar["columns"]}
    assert units["time"] == "s" and units["status"] == "bits" and units["f_pr.lift_cylinder"] == "N"
    assert sidecar["variant"] == "hiab033_arm"
