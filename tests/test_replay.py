"""``vdc-compose replay``: CSV in, generated C stepped once per row, CSV out."""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import pytest
from conftest import REPO


def nominal_row(controller, q=(0.1, 0.3, -1.0)):
    row = {name: 5.0e6 for name in controller.sensor_names}
    row.update({"p_s": 20.0e6, "p_t": 0.0})
    for joint, value in zip(("slew", "lift", "tilt"), q):
        row.update({f"q.{joint}": value, f"dq.{joint}": 0.0, f"q_d.{joint}": value + 0.01,
                    f"dq_d.{joint}": 0.0, f"ddq_d.{joint}": 0.0})  # fmt: skip
    return row


def write_csv(path, rows, columns):
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def run_replay(generated, csv_in, csv_out, *extra):
    return subprocess.run(
        [sys.executable, "-m", "vdc_compose", "replay", str(generated), str(csv_in), "-o", str(csv_out), *extra],
        cwd=REPO, capture_output=True, text=True,
    )  # fmt: skip


def test_replay_matches_direct_stepping(arm_generated, arm_controller, tmp_path):
    rows = []
    for k in range(50):
        row = nominal_row(arm_controller, q=(0.1 + 0.001 * k, 0.3, -1.0))
        row["time"] = k * 1e-3
        row["operator_note"] = "ignored"
        rows.append(row)
    columns = ["time", "operator_note", *arm_controller.sensor_names, *arm_controller.reference_names]
    write_csv(tmp_path / "in.csv", rows, columns)
    result = run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv")
    assert result.returncode == 0, result.stderr
    with (tmp_path / "out.csv").open() as handle:
        out = list(csv.DictReader(handle))
    assert len(out) == 50
    assert list(out[0])[:1] == ["time"] and "u.lift_cylinder" in out[0] and "status" in out[0]
    arm_controller.reset()
    for row, logged in zip(rows, out):
        direct = arm_controller.step({n: row[n] for n in arm_controller.sensor_names},
                                     {n: row[n] for n in arm_controller.reference_names})  # fmt: skip
        for name in arm_controller.output_names:
            assert float(logged[name]) == direct[name]
        assert int(logged["status"]) == direct["status"]


def test_replay_missing_column_is_an_error(arm_generated, arm_controller, tmp_path):
    columns = [n for n in arm_controller.sensor_names if n != "p_b.lift_cylinder"]
    columns += arm_controller.reference_names
    write_csv(tmp_path / "in.csv", [nominal_row(arm_controller)], columns)
    result = run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv")
    assert result.returncode == 2
    assert "p_b.lift_cylinder" in result.stderr and "missing required column" in result.stderr
    assert not (tmp_path / "out.csv").exists()


def test_replay_non_numeric_cell_names_row_and_column(arm_generated, arm_controller, tmp_path):
    rows = [nominal_row(arm_controller), nominal_row(arm_controller)]
    rows[1]["q.lift"] = "0,3"
    write_csv(tmp_path / "in.csv", rows, [*arm_controller.sensor_names, *arm_controller.reference_names])
    result = run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv")
    assert result.returncode == 2
    assert "in.csv:3" in result.stderr and "q.lift" in result.stderr and "'0,3'" in result.stderr
    assert "Traceback" not in result.stderr


def test_replay_nan_sensor_commands_safe_state(arm_generated, arm_controller, tmp_path):
    rows = [nominal_row(arm_controller) for _ in range(3)]
    rows[1]["p_a.lift_cylinder"] = "nan"
    write_csv(tmp_path / "in.csv", rows, [*arm_controller.sensor_names, *arm_controller.reference_names])
    result = run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv", "--allow-nonfinite")
    assert result.returncode == 0, result.stderr
    with (tmp_path / "out.csv").open() as handle:
        out = list(csv.DictReader(handle))
    bit = arm_controller.status_bits["input_nonfinite"]
    assert int(out[1]["status"]) & bit
    assert all(float(out[1][f"u.{a}"]) == 0.0 for a in ("slew_actuator", "lift_cylinder", "tilt_cylinder"))
    assert int(out[2]["status"]) & bit == 0
    assert all(math.isfinite(float(v)) for row in out for k, v in row.items() if k != "status")


def test_replay_not_a_generated_folder(tmp_path):
    (tmp_path / "in.csv").write_text("a\n1\n")
    result = run_replay(tmp_path, tmp_path / "in.csv", tmp_path / "out.csv")
    assert result.returncode == 2 and "manifest.json" in result.stderr


@pytest.mark.parametrize("content", ["", "\n"])
def test_replay_empty_csv(arm_generated, tmp_path, content):
    (tmp_path / "in.csv").write_text(content)
    result = run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
