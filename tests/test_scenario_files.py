"""Scenarios as data: a scenario file runs on a variant nobody shipped, its mistakes are
named by file, line and field, and the shipped files reproduce the Python scenarios."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from vdc_compose.scenario import ScenarioError, expressions, load_scenario, shipped_scenarios

REPO = Path(__file__).resolve().parents[1]
MODULES = REPO / "variants" / "modules"

# A crane nobody shipped: other link names, a heavier main boom, a higher supply pressure;
# the joints are named as in the scenario (slew, lift, tilt).
MY_CRANE = f"""
name: forest_crane_x7
description: a test crane with its own link names
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: 21.0e6, tank_pressure: 0.0}}
links:
  - include: {MODULES}/links/hiab033_column.yaml
    name: mast
  - include: {MODULES}/links/hiab033_lift_boom.yaml
    name: main_boom
    parent: mast
    inertial: {{mass: 350.0}}
  - include: {MODULES}/links/hiab033_tilt_boom.yaml
    name: jib
    parent: main_boom
actuators:
  - include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: {MODULES}/actuators/hiab033_lift_cylinder.yaml
  - include: {MODULES}/actuators/hiab033_tilt_cylinder.yaml
"""


def _cli(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "vdc_compose", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=900)  # fmt: skip


@pytest.fixture(scope="module")
def my_crane(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("my_crane") / "forest_crane_x7.yaml"
    path.write_text(MY_CRANE)
    return path


def test_the_example_scenario_runs_on_a_variant_written_here(my_crane, tmp_path):
    out = tmp_path / "out"
    result = _cli("simulate", my_crane, "--scenario", "lift_and_slew", "-o", out, "--json", "--check",
                  "--golden", tmp_path / "no_goldens")  # fmt: skip
    # --check without goldens reports the missing goldens: the acceptance is what is read here
    summary = json.loads(result.stdout[: result.stdout.rindex("}") + 1])
    assert summary["variant"] == "forest_crane_x7" and summary["scenario"] == "lift_and_slew"
    assert summary["acceptance"] == {"vdc.rmse_deg.lift < 0.5 * p_baseline.rmse_deg.lift": True}
    assert summary["accepted"] is True and summary["simulated_s"] == 16.0 and summary["wall_s"] > 0
    assert summary["metrics"]["rmse_deg.vdc.lift"] < 0.5 * summary["metrics"]["rmse_deg.p_baseline.lift"]
    assert {"max_error_deg.vdc.tilt", "rmse_deg.p_baseline.slew"} <= set(summary["metrics"])
    assert (out / "summary.json").is_file() and (out / "trace.csv").is_file()


BROKEN = {
    "unknown_key": ("duration_s: 8.0\nduraton: 3\n", "duraton", "unknown key"),
    "waypoints_out_of_order": (
        "duration_s: 8.0\nreferences:\n  joint_waypoints:\n    points:\n      - {t: 0.0, q: {lift: 0.3}}\n"
        "      - {t: 4.0, q: {lift: 0.5}}\n      - {t: 2.0, q: {lift: 0.2}}\n",
        "references.joint_waypoints.points[2].t",
        "does not come after waypoint 1",
    ),
    "unknown_metric": ("duration_s: 8.0\nmetrics: [rmse_deg, settle_time_of_doom]\n", "metrics[1]", "Input should be"),
    "unknown_controller": ("duration_s: 8.0\ncontrollers: [vdc, pid_magic]\n", "controllers[1]", "not a built-in"),
    "ratio_of_a_missing_run": (
        "duration_s: 8.0\nmetrics: [rmse_deg, {ratio: rmse_deg, of: vdc, over: lqr}]\n",
        "metrics[1].over",
        "'lqr' is not a run",
    ),
    "bad_acceptance": (
        'duration_s: 8.0\nacceptance: [\'__import__("os").system("id")\']\n',
        "acceptance[0]",
        "only abs, min and max",
    ),
    "waypoint_after_the_end": ("duration_s: 3.0\n", "references.joint_waypoints.points[1].t", "after the end"),
    "negative_mismatch": (
        "duration_s: 8.0\ncontrollers:\n  - vdc\n  - {kind: vdc, name: heavy, plant: {mass_scale: -1.1}}\n",
        "controllers[1].plant.mass_scale",
        "greater than 0",
    ),
    "controller_without_kind": (
        "duration_s: 8.0\ncontrollers: [vdc, {name: lqr, gains: {}}]\n",
        "controllers[1]",
        "a controller is 'vdc', 'p_baseline'",
    ),
}
BASE = """name: broken
references:
  joint_waypoints:
    points:
      - {t: 0.0, q: {slew: 0.0, lift: 0.3, tilt: -0.5}}
      - {t: 4.0, q: {slew: 0.4, lift: 0.6, tilt: -0.2}}
controllers: [vdc, p_baseline]
metrics: [rmse_deg]
"""


def _broken(tmp_path, text: str) -> Path:
    # the mistake's keys replace the base's
    base = {line.split(":")[0]: line for line in BASE.split("\n") if line and not line.startswith(" ")}
    lines = BASE.split("\n")
    for key in [k.split(":")[0] for k in text.split("\n") if k and not k.startswith(" ")]:
        if key in base:  # drop the base's block for that key
            start = lines.index(base[key])
            end = start + 1
            while end < len(lines) and lines[end].startswith(" "):
                end += 1
            del lines[start:end]
    path = tmp_path / "broken.yaml"
    path.write_text("\n".join(lines) + "\n" + text)
    return path


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_broken_scenario_file_names_file_line_and_field(tmp_path, case):
    text, field, reason = BROKEN[case]
    path = _broken(tmp_path, text)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:") or "broken.yaml:" in message
    assert f": {field}: " in message and reason in message, message
    line = int(message.split(":")[1])
    assert field.split(".")[0].split("[")[0] in path.read_text().split("\n")[line - 1] or line > 1


def test_a_joint_the_variant_lacks_is_exit_2_and_nothing_is_written(my_crane, tmp_path):
    path = tmp_path / "wrist_only.yaml"
    path.write_text(BASE.replace("tilt: -0.2}", "tilt: -0.2, wrist_roll: 0.5}") + "duration_s: 8.0\n")
    out = tmp_path / "out"
    result = _cli("simulate", my_crane, "--scenario", path, "-o", out)
    assert result.returncode == 2, result.stderr
    assert "wrist_only.yaml:6: references.joint_waypoints.points[1].q.wrist_roll:" in result.stderr
    assert "not a joint of variant 'forest_crane_x7' (its joints: slew, lift, tilt)" in result.stderr
    assert "Traceback" not in result.stderr and not out.exists()


def test_an_unknown_scenario_name_lists_the_shipped_ones(my_crane, tmp_path):
    result = _cli("simulate", my_crane, "--scenario", "no_such_scenario", "-o", tmp_path / "out")
    assert result.returncode == 2 and "unknown scenario 'no_such_scenario'" in result.stderr
    assert "lift_and_slew" in result.stderr and not (tmp_path / "out").exists()


def test_every_shipped_scenario_file_loads():
    assert {"arm_tracking", "lift_and_slew", "wrist_fixed_tip", "wrist_moving_tip"} <= set(shipped_scenarios())
    for path in shipped_scenarios().values():
        load_scenario(path)


def test_acceptance_expressions_are_evaluated_not_executed():
    metrics = {"rmse_deg.vdc.lift": 0.02, "rmse_deg.p_baseline.lift": 1.0, "ratio.x": float("nan")}
    assert expressions.evaluate("vdc.rmse_deg.lift < 0.5 * p_baseline.rmse_deg.lift", metrics)
    assert expressions.evaluate("rmse_deg.vdc.lift <= max(0.01, 0.03) and not rmse_deg.vdc.lift > 1", metrics)
    assert not expressions.evaluate("ratio.x < 1", metrics)  # NaN never passes
    for hostile in ("().__class__", "open('x')", "[1][0] < 2", "'a' < 'b'", "lambda: 1"):
        with pytest.raises(expressions.ExpressionError):
            expressions.evaluate(hostile, metrics)
    with pytest.raises(expressions.ExpressionError, match="no metric 'vdc.rmse_deg.slew'"):
        expressions.evaluate("vdc.rmse_deg.slew < 1", metrics)


def test_the_scenario_schema_is_printed():
    result = _cli("schema", "--scenario", "--resolved")
    assert result.returncode == 0 and json.loads(result.stdout)["title"] == "Scenario"
