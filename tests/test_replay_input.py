"""``replay`` reads hostile CSV strictly and streams it (issue 11, item 12): each fault is
exit 2 naming the row and column, memory does not grow with the file, the output gets the
user's umask and a failure never touches an existing output file."""

from __future__ import annotations

import csv
import json
import os
import stat
import subprocess
import sys
import textwrap

import pytest
from conftest import REPO
from test_replay import nominal_row, run_replay, write_csv


def inputs(controller) -> list[str]:
    return [*controller.sensor_names, *controller.reference_names]


def csv_text(controller, rows: int = 3, extra: dict | None = None) -> str:
    """Header + ``rows`` nominal rows as text; ``extra`` = {(row, column): cell} overrides (row 0 = first)."""
    columns = ["time", *inputs(controller)]
    lines = [",".join(columns)]
    for k in range(rows):
        row = nominal_row(controller)
        row["time"] = k * 1e-3
        cells = [repr(float(row[c])) for c in columns]
        for (r, column), cell in (extra or {}).items():
            if r == k:
                cells[columns.index(column)] = cell
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def refused(result, *phrases: str) -> None:
    assert result.returncode == 2, result
    assert "Traceback" not in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    for phrase in phrases:
        assert phrase in result.stderr, f"{phrase!r} not in {result.stderr!r}"


def test_bom_is_stripped_and_the_first_column_read(arm_generated, arm_controller, tmp_path):
    text = csv_text(arm_controller)
    (tmp_path / "plain.csv").write_text(text, encoding="utf-8")
    (tmp_path / "bom.csv").write_text(text, encoding="utf-8-sig")
    assert (tmp_path / "bom.csv").read_bytes().startswith(b"\xef\xbb\xbf")
    plain = run_replay(arm_generated, tmp_path / "plain.csv", tmp_path / "plain_out.csv")
    bom = run_replay(arm_generated, tmp_path / "bom.csv", tmp_path / "bom_out.csv")
    assert plain.returncode == 0 and bom.returncode == 0, bom.stderr
    assert (tmp_path / "plain_out.csv").read_bytes() == (tmp_path / "bom_out.csv").read_bytes()
    assert (tmp_path / "bom_out.csv").read_text().startswith("time,")


def test_duplicated_column_is_refused(arm_generated, arm_controller, tmp_path):
    text = csv_text(arm_controller).splitlines()
    text = [line + ("," + line.split(",")[3]) for line in text]  # repeat the third input column
    name = text[0].split(",")[3]
    (tmp_path / "in.csv").write_text("\n".join(text) + "\n")
    refused(run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv"),
            "in.csv:1:", f"column '{name}' appears 2 times", "columns 4, ")  # fmt: skip
    assert not (tmp_path / "out.csv").exists()


def test_latin1_bytes_name_row_and_column(arm_generated, arm_controller, tmp_path):
    text = csv_text(arm_controller).splitlines()
    text[0] += ",operator_note"
    text[1] += ",ok"
    text[2] += ",Kran \xe4"
    text[3] += ",ok"
    (tmp_path / "in.csv").write_bytes(("\n".join(text) + "\n").encode("latin-1"))
    width = len(text[0].split(","))
    refused(run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv"),
            "in.csv:3:", f"column {width}", "0xe4", "UTF-8")  # fmt: skip


def test_huge_cell_names_row_and_column(arm_generated, arm_controller, tmp_path):
    text = csv_text(arm_controller, extra={(1, "q.lift"): "1" * 200_000})
    (tmp_path / "in.csv").write_text(text)
    column = ["time", *inputs(arm_controller)].index("q.lift") + 1
    refused(run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv"),
            "in.csv:3:", "longer than 128 kB", f"column {column} holds")  # fmt: skip


@pytest.mark.parametrize(
    ("cell", "phrase"),
    [
        ("1_000", "plain decimal"),
        ("0x10", "plain decimal"),
        ("nan", "plain decimal"),
        ("inf", "plain decimal"),
        ("1e999", "overflows"),
        ("", "plain decimal"),
        ("1.0.0", "plain decimal"),
    ],
)
def test_unparsable_or_nonfinite_number_names_row_and_column(arm_generated, arm_controller, tmp_path, cell, phrase):
    (tmp_path / "in.csv").write_text(csv_text(arm_controller, extra={(1, "p_a.lift_cylinder"): cell}))
    refused(run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv"),
            "in.csv:3:", "column 'p_a.lift_cylinder'", phrase)  # fmt: skip


def test_nul_byte_names_the_row(arm_generated, arm_controller, tmp_path):
    (tmp_path / "in.csv").write_text(csv_text(arm_controller, extra={(0, "q.lift"): "0.1\x00"}))
    refused(run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv"), "in.csv:2:")


def test_short_row_is_refused(arm_generated, arm_controller, tmp_path):
    lines = csv_text(arm_controller).splitlines()
    lines[2] = lines[2].rsplit(",", 1)[0]
    (tmp_path / "in.csv").write_text("\n".join(lines) + "\n")
    refused(run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv"), "in.csv:3:", "row has")


def test_output_gets_the_user_umask(arm_generated, arm_controller, tmp_path):
    write_csv(tmp_path / "in.csv", [nominal_row(arm_controller)], inputs(arm_controller))
    command = [sys.executable, "-m", "vdc_compose", "replay", str(arm_generated), str(tmp_path / "in.csv"),
               "-o", str(tmp_path / "out.csv")]  # fmt: skip
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, preexec_fn=lambda: os.umask(0o022))
    assert done.returncode == 0, done.stderr
    assert stat.S_IMODE((tmp_path / "out.csv").stat().st_mode) == 0o644


def test_failure_keeps_the_existing_output_and_leaves_no_temporary(arm_generated, arm_controller, tmp_path):
    (tmp_path / "out.csv").write_text("precious\n")
    (tmp_path / "in.csv").write_text(csv_text(arm_controller, rows=50, extra={(40, "q.lift"): "bad"}))
    refused(run_replay(arm_generated, tmp_path / "in.csv", tmp_path / "out.csv"), "in.csv:42:", "'bad'")
    assert (tmp_path / "out.csv").read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv", "out.csv"]


@pytest.mark.parametrize("how", ["same path", "another spelling", "a link to it", "its units file"])
def test_an_output_that_is_the_input_log_is_refused_and_the_log_kept(arm_generated, arm_controller, tmp_path, how):
    log = tmp_path / "log.csv"
    if how == "its units file":
        log = tmp_path / "out.csv.units.json"  # a log unluckily named as the output's units file
    log.write_text(csv_text(arm_controller))
    before = log.read_bytes()
    output = {"same path": log, "another spelling": tmp_path / "." / log.name, "a link to it": tmp_path / "link.csv",
              "its units file": tmp_path / "out.csv"}[how]  # fmt: skip
    if how == "a link to it":
        output.symlink_to(log)
    refused(run_replay(arm_generated, log, output), "is the input log", "give another -o")
    assert log.read_bytes() == before


_MEASURE = textwrap.dedent(
    """
    import json, resource, subprocess, sys
    done = subprocess.run(sys.argv[1:], capture_output=True, text=True)
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(json.dumps({"code": done.returncode, "stderr": done.stderr, "rss_mb": rss}))
    """
)


def replay_rss_mb(generated, csv_in, csv_out) -> dict:
    command = [sys.executable, "-c", _MEASURE, sys.executable, "-m", "vdc_compose", "replay", str(generated),
               str(csv_in), "-o", str(csv_out)]  # fmt: skip
    return json.loads(subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300).stdout)


def test_memory_does_not_grow_with_the_file(arm_generated, arm_controller, tmp_path):
    """3 MB of rows cost no more memory than 30 rows (loading everything took ~17x the file;
    benchmarks/replay_memory.py measures 200 MB)."""
    row = csv_text(arm_controller, rows=1).splitlines()[1]
    header = csv_text(arm_controller, rows=1).splitlines()[0]
    (tmp_path / "small.csv").write_text(header + "\n" + (row + "\n") * 30)
    copies = 3_000_000 // len(row)
    (tmp_path / "large.csv").write_text(header + "\n" + (row + "\n") * copies)
    small = replay_rss_mb(arm_generated, tmp_path / "small.csv", tmp_path / "small_out.csv")
    large = replay_rss_mb(arm_generated, tmp_path / "large.csv", tmp_path / "large_out.csv")
    assert small["code"] == 0 and large["code"] == 0, large["stderr"]
    with (tmp_path / "large_out.csv").open() as handle:
        assert sum(1 for _ in csv.reader(handle)) == copies + 1
    assert large["rss_mb"] - small["rss_mb"] < 20, (small, large)


def test_graph_and_urdf_outputs_get_the_user_umask(tmp_path):
    """The same rule for the single files ``graph`` and ``urdf`` write (mkstemp made them 0600)."""
    for command, name in (("graph", "arm.svg"), ("urdf", "arm.urdf")):
        done = subprocess.run(
            [sys.executable, "-m", "vdc_compose", command, "variants/hiab033_arm.yaml", "-o", str(tmp_path / name)],
            cwd=REPO, capture_output=True, text=True, preexec_fn=lambda: os.umask(0o022),
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, command
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.svg", "arm.urdf"]
