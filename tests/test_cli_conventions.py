"""CLI conventions: --version, choices for enumerations, flags, logging levels, JSON output,
and "did you mean" on misspelt keys and signal names."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FLAGSHIP = REPO / "variants" / "hiab033_arm.yaml"
MODULES = REPO / "variants" / "modules"


def _cli(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "vdc_compose", *map(str, args)], capture_output=True, text=True,
                          cwd=REPO, timeout=600, **kwargs)  # fmt: skip


def _flat(text: str) -> str:
    return " ".join(text.replace("│", " ").split())


def test_version_flag():
    result = _cli("--version")
    assert result.returncode == 0 and result.stdout.startswith("vdc-compose ") and "CasADi 3.7.2" in result.stdout


def test_enumerations_show_their_choices_and_refuse_others(tmp_path):
    assert "<double|float>" in _flat(_cli("replay", "--help", env={"COLUMNS": "160", "PATH": ""}).stdout)
    result = _cli("replay", REPO / "generated" / "hiab033_arm", tmp_path / "x.csv", "-o", tmp_path / "y.csv",
                  "--real", "half")  # fmt: skip
    assert result.returncode == 2 and "'half' is not one of 'double', 'float'" in _flat(result.stderr)


def test_flags_have_no_bool_label():
    text = _cli("compose", "--help", env={"COLUMNS": "160", "PATH": ""}).stdout
    force = next(line for line in text.splitlines() if "--force" in line)
    assert "<bool>" not in force and "--no-force" not in force


def test_a_misspelt_key_gets_a_suggestion(tmp_path):
    path = tmp_path / "typo.yaml"
    path.write_text(f"name: typo\nbase: {{include: {MODULES}/base/fixed_z_up.yaml}}\nlinks:\n"
                    f"  - include: {MODULES}/links/hiab033_column.yaml\n    inertal: {{mass: 3.0}}\n")  # fmt: skip
    result = _cli("prove", path)
    assert result.returncode == 2
    assert "typo.yaml:5: links[0].inertal: unknown key; did you mean 'inertial'?" in result.stderr


def test_c_style_column_names_get_a_hint(tmp_path):
    manifest = json.loads((REPO / "generated/hiab033_arm/manifest.json").read_text())
    names = [s["name"] for s in manifest["inputs"]]
    header = [n.replace(".", "_") for n in names]
    csv = tmp_path / "log.csv"
    csv.write_text(",".join(header) + "\n" + ",".join("0" for _ in header) + "\n")
    result = _cli("replay", REPO / "generated/hiab033_arm", csv, "-o", tmp_path / "out.csv")
    assert result.returncode == 2 and "did you mean: 'q_slew' -> 'q.slew'" in result.stderr
    assert not (tmp_path / "out.csv").exists()


def test_quiet_hides_warnings_and_verbose_is_accepted(tmp_path):
    path = tmp_path / "grams.yaml"
    text = FLAGSHIP.read_text().replace("name: hiab033_arm", "name: grams_arm")
    text = text.replace("include: modules/", f"include: {MODULES.as_posix()}/")
    boom = f"  - include: {MODULES.as_posix()}/links/hiab033_lift_boom.yaml"
    text = text.replace(boom, boom + "\n    inertial: {mass: 307300.0}")
    path.write_text(text)
    loud = _cli("prove", path)
    assert "warning:" in loud.stderr and "mass" in loud.stderr
    quiet = _cli("-q", "prove", path)
    assert "warning:" not in quiet.stderr and quiet.returncode == loud.returncode
    assert _cli("-v", "prove", FLAGSHIP).returncode == 0


def test_compose_json(tmp_path):
    result = _cli("compose", FLAGSHIP, "-o", tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["written"] is True and report["certificate"] == "PROVEN" and report["files"] > 10
    assert Path(report["target"]) == tmp_path / "hiab033_arm"


@pytest.mark.parametrize("command", ["compose", "prove", "simulate", "bench"])
def test_json_on_the_main_commands(command):
    assert "--json" in _cli(command, "--help", env={"COLUMNS": "160", "PATH": ""}).stdout


def test_shell_completion_is_offered():
    assert "--show-completion" in _cli("--help", env={"COLUMNS": "160", "PATH": ""}).stdout
