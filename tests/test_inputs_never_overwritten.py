"""A command's output never replaces its own input file: `urdf` and `from-urdf` refuse an -o that
is their input (however spelled, or through a link) or that ends like a file of the other format,
before any work, with exit 2 and the file left as it was (replay: tests/test_replay_input.py)."""

from __future__ import annotations

import shutil

import pytest
from conftest import FLAGSHIP, REPO
from typer.testing import CliRunner

from vdc_compose.cli import app


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture
def user_variant(tmp_path):
    """A variant of the user's, with its module library beside it (no shipped path is written)."""
    shutil.copytree(REPO / "variants" / "modules", tmp_path / "modules")
    path = tmp_path / "yard_crane_q.yaml"
    path.write_text(FLAGSHIP.read_text().replace("name: hiab033_arm", "name: yard_crane_q"))
    return path


@pytest.mark.parametrize("how", ["same path", "another spelling", "a link to it", "a module file", "any yaml name"])
def test_urdf_export_refuses_to_replace_a_variant_or_module_file(user_variant, tmp_path, how):
    module = tmp_path / "modules" / "links" / "hiab033_column.yaml"
    output = {"same path": user_variant, "another spelling": tmp_path / "modules" / ".." / user_variant.name,
              "a link to it": tmp_path / "link.urdf", "a module file": module,
              "any yaml name": tmp_path / "robot.yml"}[how]  # fmt: skip
    if how == "a link to it":
        output.symlink_to(user_variant)
    before = {p: p.read_bytes() for p in (user_variant, module)}
    result = invoke("urdf", user_variant, "-o", output)
    assert result.exit_code == 2, result.output
    assert "give another -o" in result.output and "Traceback" not in result.output
    assert {p: p.read_bytes() for p in before} == before
    assert how != "any yaml name" or not output.exists()


def test_urdf_export_then_skeleton_import_refuse_each_others_input(user_variant, tmp_path):
    urdf = tmp_path / "yard.urdf"
    assert invoke("urdf", user_variant, "-o", urdf).exit_code == 0
    text = urdf.read_bytes()
    for output in (urdf, tmp_path / "other.urdf", tmp_path / "robot.xml"):
        result = invoke("from-urdf", urdf, "-o", output)
        assert result.exit_code == 2 and "give another -o" in result.output, result.output
    assert urdf.read_bytes() == text and not (tmp_path / "other.urdf").exists()
    result = invoke("from-urdf", urdf, "-o", tmp_path / "skeleton.yaml")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "skeleton.yaml").read_text().count("yard_crane_q") >= 1
