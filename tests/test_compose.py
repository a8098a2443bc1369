"""Compose end to end: determinism, atomic writes, hash-based skipping, the CLI."""

from __future__ import annotations

import filecmp
import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import FLAGSHIP, REPO, SHIPPED

from vdc_compose import pipeline
from vdc_compose.codegen import writer


def run_cli(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "vdc_compose", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True)  # fmt: skip


def tree(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_compose_twice_is_byte_identical(tmp_path):
    a = pipeline.compose(FLAGSHIP, tmp_path / "a").target
    b = pipeline.compose(FLAGSHIP, tmp_path / "b").target
    assert tree(a) == tree(b)
    assert len(tree(a)) >= 20


@pytest.fixture(scope="module")
def freshly_composed(tmp_path_factory):
    """A shipped variant composed now, once per module (the other tests read the committed
    folders, which this file's next test holds to these bytes)."""
    out, done = tmp_path_factory.mktemp("all-generated"), {}

    def compose(path: Path) -> Path:
        if path.stem not in done:
            done[path.stem] = pipeline.compose(path, out).target
        return done[path.stem]

    return compose


# The flagship in the default run; every other shipped folder in the slow set (25 s of
# composing), which .ci/run's last step repeats anyway by regenerating every folder and
# comparing byte for byte.
@pytest.mark.parametrize(
    "variant", [v if v == FLAGSHIP else pytest.param(v, marks=pytest.mark.slow) for v in SHIPPED], ids=lambda p: p.stem
)
def test_committed_generated_folder_is_current(variant, freshly_composed):
    committed = REPO / "generated" / variant.stem
    assert committed.is_dir(), f"generated/{variant.stem} is not committed"
    fresh = freshly_composed(variant)
    assert tree(committed) == tree(fresh), filecmp.dircmp(committed, fresh).report()


def test_layout_of_the_generated_folder(arm_generated):
    manifest = json.loads((arm_generated / "manifest.json").read_text())
    prefix = manifest["prefix"]
    assert prefix == "hiab033_arm"
    for name in ("manifest.json", "proof.md", "sog.svg", "sog.dot", "Makefile", "CMakeLists.txt", f"{prefix}.h",
                 f"{prefix}.c", f"{prefix}_config.h", f"{prefix}.py"):  # fmt: skip
        assert (arm_generated / name).is_file(), name
    for subsystem in manifest["subsystems"]:
        for file in subsystem["kernel_files"]:
            assert (arm_generated / file).is_file()
        assert all(k.startswith(f"{prefix}_{subsystem['name']}_") for k in subsystem["kernels"])
    names = {s["name"]: s["unit"] for s in manifest["inputs"] + manifest["outputs"]}
    for joint in ("slew", "lift", "tilt"):
        assert names[f"q.{joint}"] == "rad" and names[f"dq.{joint}"] == "rad/s"
        assert names[f"q_d.{joint}"] == "rad" and names[f"ddq_d.{joint}"] == "rad/s^2"
        assert names[f"tau_r.{joint}"] == "N m"
    for actuator in ("slew_actuator", "lift_cylinder", "tilt_cylinder"):
        assert names[f"p_a.{actuator}"] == "Pa" and names[f"p_b.{actuator}"] == "Pa"
        assert names[f"u.{actuator}"] == "1" and names[f"f_pr.{actuator}"] == "N"
    assert names["p_s"] == names["p_t"] == "Pa"
    assert names["status"] == "bits"
    assert manifest["tools"]["casadi"] == "3.7.2"


def test_unchanged_input_skips_regeneration(tmp_path):
    first = pipeline.compose(FLAGSHIP, tmp_path)
    assert first.written
    second = pipeline.compose(FLAGSHIP, tmp_path)
    assert not second.written
    edited = first.target / "hiab033_arm.c"
    edited.write_text("edited by hand")  # no longer the file the marker lists: recomposed
    third = pipeline.compose(FLAGSHIP, tmp_path)
    assert third.written and edited.read_text() != "edited by hand"
    fourth = pipeline.compose(FLAGSHIP, tmp_path, force=True)
    assert fourth.written


def test_changed_variant_regenerates(tmp_path):
    variant = tmp_path / "v" / "hiab033_arm.yaml"
    variant.parent.mkdir()
    text = FLAGSHIP.read_text().replace("modules/", f"{(REPO / 'variants' / 'modules').as_posix()}/")
    variant.write_text(text)
    first = pipeline.compose(variant, tmp_path / "out")
    variant.write_text(text.replace("supply_pressure: 20.0e6", "supply_pressure: 21.0e6"))
    second = pipeline.compose(variant, tmp_path / "out")
    assert second.written and second.input_hash != first.input_hash


def test_failing_compose_leaves_existing_folder_untouched(tmp_path, monkeypatch):
    target = pipeline.compose(FLAGSHIP, tmp_path).target
    before = tree(target)
    real_write = writer.write_durably
    calls = {"n": 0}

    def failing_write(path, data):
        calls["n"] += 1
        if calls["n"] == 5:
            raise OSError(28, "No space left on device")
        return real_write(path, data)

    monkeypatch.setattr(writer, "write_durably", failing_write)
    with pytest.raises(writer.DiskWriteError, match="No space left on device"):
        pipeline.compose(FLAGSHIP, tmp_path, force=True)
    monkeypatch.undo()
    assert tree(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [".hiab033_arm.lock", "hiab033_arm"]  # no staging left


def test_cli_compose_and_up_to_date(tmp_path):
    first = run_cli("compose", FLAGSHIP, "-o", tmp_path)
    assert first.returncode == 0, first.stderr
    assert "wrote" in first.stdout
    again = run_cli("compose", FLAGSHIP, "-o", tmp_path)
    assert again.returncode == 0 and "up to date" in again.stdout


def test_cli_missing_variant_file_is_bad_input(tmp_path):
    result = run_cli("compose", tmp_path / "nope.yaml", "-o", tmp_path / "out")
    assert result.returncode == 2
    assert "nope.yaml" in result.stderr and "does not exist" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_cli_schema_is_json_schema():
    result = run_cli("schema", "--resolved")
    assert result.returncode == 0
    schema = json.loads(result.stdout)
    assert schema["title"] == "Variant"
    assert "links" in schema["properties"]
    mass = schema["$defs"]["Inertial"]["properties"]["mass"]
    assert mass["exclusiveMinimum"] == 0 and "[kg]" in mass["description"]


@pytest.mark.parametrize("suffix", [".dot", ".svg"])
def test_cli_graph(tmp_path, suffix):
    out = tmp_path / f"sog{suffix}"
    result = run_cli("graph", FLAGSHIP, "-o", out)
    assert result.returncode == 0, result.stderr
    text = out.read_text()
    for name in ("base", "column", "lift_boom", "tilt_boom", "lift_cylinder", "B_lift"):
        assert name in text
    if suffix == ".svg":
        import xml.etree.ElementTree as ET

        ET.fromstring(text)  # well-formed


def test_cli_graph_rejects_unknown_format(tmp_path):
    result = run_cli("graph", FLAGSHIP, "-o", tmp_path / "sog.bmp")
    assert result.returncode == 2 and ".dot, .svg, .png or .pdf" in result.stderr


def test_cli_urdf(tmp_path):
    out = tmp_path / "arm.urdf"
    result = run_cli("urdf", FLAGSHIP, "-o", out)
    assert result.returncode == 0, result.stderr
    assert '<joint name="lift" type="revolute">' in out.read_text()


def test_help_has_examples():
    """In one process (six CLI start-ups cost 10 s); the other tests here run the CLI as a process."""
    from typer.testing import CliRunner

    from vdc_compose.cli import app

    for command in ("compose", "graph", "urdf", "replay", "bench", "schema"):
        result = CliRunner().invoke(app, [command, "--help"])
        assert result.exit_code == 0, result.output
        assert "Example: vdc-compose" in result.output, command
