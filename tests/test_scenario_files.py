"""Scenarios as data: a scenario file runs on a variant nobody shipped, its mistakes are
named by file, line and field, and the shipped files reproduce the Python scenarios."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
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
    # the example asks the tilt joint for -0.2 rad, past its upper limit -0.45: it runs, and says so,
    # and the summary says how long the VDC's status word flagged the tilt cylinder at its end stop
    assert summary["status_s"]["vdc"]["end_stop"] > 5.0 and "p_baseline" not in summary["status_s"]
    assert "lift_and_slew.yaml:11: references.joint_waypoints.points[1].q.tilt: -0.2 rad is outside the limits " \
           "[-2, -0.45] rad of joint 'tilt' of variant 'forest_crane_x7'" in result.stderr


def test_status_seconds_count_each_bit_per_run():
    from types import SimpleNamespace

    from vdc_compose.pipeline import status_seconds

    bits = {"status_bits": [{"name": "end_stop", "bit": 3}, {"name": "saturated", "bit": 5}]}
    time = np.arange(10) * 1e-3
    status = np.zeros(10, dtype=np.int64)
    status[2:6] |= 1 << 3
    status[5] |= 1 << 5
    runs = {"vdc": SimpleNamespace(time=time, status=status), "quiet": SimpleNamespace(time=time, status=0 * status)}
    assert status_seconds(SimpleNamespace(runs=runs), bits) == {"vdc": {"end_stop": 0.004, "saturated": 0.001}}


def test_a_waypoint_outside_the_joint_limits_warns_once_per_value_and_only_then(tmp_path, caplog):
    from vdc_compose.sim.scenario_run import bind
    from vdc_compose.variant import load_variant

    variant = load_variant(REPO / "variants" / "hiab033_arm.yaml")
    inside = tmp_path / "inside.yaml"
    inside.write_text("name: inside\nduration_s: 2.0\nreferences:\n  joint_waypoints:\n    points:\n"
                      "      - {t: 0.0, q: {lift: 0.3, tilt: -0.5}}\n      - {t: 1.0, q: {lift: 1.05, tilt: -2.0}}\n"
                      "controllers: [vdc]\nmetrics: [rmse_deg]\n")
    with caplog.at_level("WARNING", logger="vdc_compose.input"):
        bind(load_scenario(inside), variant, warn=True)  # both limits reached exactly: no warning
    assert caplog.records == []
    outside = tmp_path / "outside.yaml"
    outside.write_text(inside.read_text().replace("lift: 1.05", "lift: 1.2") + "initial_q: {slew: -4.0}\n")
    with caplog.at_level("WARNING", logger="vdc_compose.input"):
        bind(load_scenario(outside), variant, warn=True)
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 2, messages
    assert messages[0].startswith(f"{outside}:7: references.joint_waypoints.points[1].q.lift: 1.2 rad is outside "
                                  "the limits [-0.5, 1.05] rad of joint 'lift'")  # fmt: skip
    assert messages[1].startswith(f"{outside}:10: initial_q.slew: -4 rad is outside the limits")
    caplog.clear()
    with caplog.at_level("WARNING", logger="vdc_compose.input"):
        bind(load_scenario(outside), variant)  # each run of a sweep binds again: silent
    assert caplog.records == []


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
    # these three ran into tracebacks (an infinite angle, 131 TiB of trace) before the
    # scenario's numbers were all required finite and its duration at most an hour
    "infinite_waypoint": (
        "duration_s: 8.0\nreferences:\n  joint_waypoints:\n    points:\n      - {t: 0.0, q: {lift: .inf}}\n",
        "references.joint_waypoints.points[0].q.lift",
        "must be a finite number",
    ),
    "infinite_duration": ("duration_s: .inf\n", "duration_s", "must be a finite number"),
    "duration_of_a_decade": ("duration_s: 3.0e8\n", "duration_s", "less than or equal to 3600"),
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


def test_a_run_shorter_than_two_control_periods_is_exit_2_and_nothing_is_written(my_crane, tmp_path):
    path = tmp_path / "blink.yaml"
    one_point = BASE.replace("      - {t: 4.0, q: {slew: 0.4, lift: 0.6, tilt: -0.2}}\n", "")
    path.write_text(one_point + "duration_s: 0.0012\n")
    out = tmp_path / "out"
    result = _cli("simulate", my_crane, "--scenario", path, "-o", out)
    assert result.returncode == 2, result.stderr
    assert "blink.yaml:8: duration_s: 0.0012 s is less than two control periods of variant 'forest_crane_x7' " \
           "(1000 Hz: 0.002 s)" in result.stderr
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
    # joint names that are Python keywords (raise, lambda, if) are metric names like any other
    keywords = {"rmse_deg.vdc.raise": 0.1, "rmse_deg.p_baseline.lambda": 1.0, "settling_time_s.vdc.if": 2.0}
    assert expressions.evaluate("vdc.rmse_deg.raise < 0.5 * p_baseline.rmse_deg.lambda and vdc.settling_time_s.if "
                                "< 3", keywords)  # fmt: skip


def test_the_scenario_schema_is_printed():
    result = _cli("schema", "--scenario", "--resolved")
    assert result.returncode == 0 and json.loads(result.stdout)["title"] == "Scenario"
    sections = set(json.loads(result.stdout)["$defs"])
    assert {"TcpWaypoints", "Sine", "InitialTcp", "PlatformMotion", "Machine", "Settling", "Speedup", "Payload",
            "PayloadEvent"} <= sections  # fmt: skip


# -- a variant whose names no shipped file uses -------------------------------------------

# The flagship's parts with every joint and actuator renamed (swing, raise, fold): nothing
# shipped names them, so only the scenario file below can drive it. `raise` is a Python
# keyword: acceptance expressions must still name it.
RENAMED = f"""
name: renamed_crane
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
links:
  - include: {MODULES}/links/hiab033_column.yaml
    name: mast
    joint: {{name: swing}}
  - include: {MODULES}/links/hiab033_lift_boom.yaml
    name: main_boom
    parent: mast
    joint: {{name: raise}}
  - include: {MODULES}/links/hiab033_tilt_boom.yaml
    name: jib
    parent: main_boom
    joint: {{name: fold}}
actuators:
  - {{include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml, name: swing_drive, joint: swing}}
  - {{include: {MODULES}/actuators/hiab033_lift_cylinder.yaml, name: raise_cylinder, joint: raise}}
  - {{include: {MODULES}/actuators/hiab033_tilt_cylinder.yaml, name: fold_cylinder, joint: fold}}
"""
SWING_AND_RAISE = """name: swing_and_raise
duration_s: 6.0
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {swing: 0.0, raise: 0.3, fold: -0.5}}
      - {t: 4.0, q: {swing: 0.4, raise: 0.6, fold: -0.2}}
controllers: [vdc, p_baseline]
metrics: [rmse_deg, max_error_deg, {settling_time: raise, threshold: 0.02}]
acceptance:
  - vdc.rmse_deg.raise < 0.5 * p_baseline.rmse_deg.raise
  - vdc.settling_time_s.raise < 4.5
"""


@pytest.fixture(scope="module")
def renamed(tmp_path_factory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("renamed")
    (folder / "renamed_crane.yaml").write_text(RENAMED)
    (folder / "swing_and_raise.yaml").write_text(SWING_AND_RAISE)
    return folder / "renamed_crane.yaml", folder / "swing_and_raise.yaml"


def test_a_scenario_written_here_runs_on_a_variant_written_here(renamed, tmp_path):
    """The issue's example, with the renamed joints: composed, simulated, acceptance evaluated."""
    variant, scenario = renamed
    result = _cli("simulate", variant, "--scenario", scenario, "-o", tmp_path / "out", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["variant"] == "renamed_crane" and summary["scenario"] == "swing_and_raise"
    assert summary["accepted"] is True and all(summary["acceptance"].values()), summary["acceptance"]
    metrics = summary["metrics"]
    assert {"rmse_deg.vdc.swing", "max_error_deg.p_baseline.fold", "overshoot_deg.vdc.raise"} <= set(metrics)
    assert 0.0 < metrics["settling_time_s.vdc.raise"] < 4.5  # counted from the start of the move (t = 0)
    assert summary["simulated_s"] == 12.0 and summary["wall_s"] > 0
    # stderr is a pipe here: one progress line per 10 %, not a bar
    progress = [line for line in result.stderr.splitlines() if line.startswith("swing_and_raise: ")]
    assert progress == [f"swing_and_raise: {p} %" for p in range(10, 100, 10)], result.stderr
    written = {path.name for path in (tmp_path / "out").iterdir()}
    assert {"error_raise.png", "valves_raise_cylinder.png", "summary.json", "trace.csv"} <= written


needs_make = pytest.mark.skipif(shutil.which("make") is None or shutil.which("cc") is None,
                                reason="make and a C compiler are needed")  # fmt: skip


@needs_make
def test_compose_testbench_from_a_scenario_file(renamed, tmp_path):
    """``compose --testbench FILE.yaml`` on the renamed variant: the bench is named after the
    scenario, records its first VDC run and passes ``make testbench``."""
    variant, scenario = renamed
    result = _cli("compose", variant, "-o", tmp_path, "--testbench", scenario, "--testbench-ticks", "300")
    assert result.returncode == 0, result.stderr
    folder = tmp_path / "renamed_crane"
    entry = json.loads((folder / "manifest.json").read_text())["testbench"]
    assert entry["scenario"] == "swing_and_raise" and entry["ticks"] == 300
    assert "testbench_swing_and_raise.c" in entry["files"]
    run = subprocess.run(["make", "-s", "testbench"], cwd=folder, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and "PASS" in run.stdout, run.stdout + run.stderr


def test_compose_testbench_with_a_scenario_that_does_not_fit_is_exit_2(renamed, tmp_path):
    """The shipped lift_and_slew names slew, lift and tilt: the renamed crane has none."""
    variant, _ = renamed
    result = _cli("compose", variant, "-o", tmp_path / "out", "--testbench", "lift_and_slew")
    assert result.returncode == 2, result.stderr
    assert "lift_and_slew.yaml:10: references.joint_waypoints.points[0].q.slew: joint 'slew' is not a joint of " \
           "variant 'renamed_crane' (its joints: swing, raise, fold)" in result.stderr  # fmt: skip
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


# -- the new sections: mistakes, references, machine ----------------------------------------

TCP_BASE = """name: broken_tcp
duration_s: 6.0
references:
  tcp_waypoints:
    relative: true
    solve: [lift, tilt]
    points:
      - {t: 1.0}
      - {t: 3.0, p: {x: 0.2, z: 0.1}}
controllers: [vdc]
metrics: [tcp_error_rms_mm]
"""
BROKEN_TCP = {
    "tcp_waypoints_out_of_order": (("{t: 3.0,", "{t: 0.5,"), "references.tcp_waypoints.points[1].t",
                                   "does not come after waypoint 0"),
    "both_kinds_of_waypoints": (("controllers:", "  joint_waypoints: {points: [{t: 0.0}]}\ncontrollers:"),
                                "references", "either joint_waypoints or tcp_waypoints"),
    "solve_count": (("solve: [lift, tilt]", "solve: [lift]"), "references.tcp_waypoints.solve",
                    "1 joint(s) to solve for 2 TCP coordinate(s)"),
    "unknown_axis": (("z: 0.1", "w: 0.1"), "references.tcp_waypoints.points[1].p.w", "Input should be"),
    "speedup_without_settling": (("metrics: [tcp_error_rms_mm]",
                                  "metrics: [{speedup: settling_time_s, of: vdc, over: vdc}]"),
                                 "metrics[0]", "list a settling_time metric too"),
    "settling_of_nothing": (("metrics: [tcp_error_rms_mm]", "metrics: [{settling_time: tcp.q}]"),
                            "metrics[0].settling_time", "String should match pattern"),
    "threshold_of_one": (("metrics: [tcp_error_rms_mm]", "metrics: [{settling_time: tcp.x, threshold: 1.0}]"),
                         "metrics[0].threshold", "less than 1"),
    "initial_tcp_count": (("controllers:", "initial_tcp: {p: {x: 3.0, z: 0.5}, solve: [lift]}\ncontrollers:"),
                          "initial_tcp.solve", "1 joint(s) to solve for 2 TCP coordinate(s)"),
    "negative_supply": (("controllers:", "plant: {machine: {supply_pressure: -1.0}}\ncontrollers:"),
                        "plant.machine.supply_pressure", "greater than 0"),
    "unknown_platform_field": (("controllers:", "plant: {platform_motion: {yaw_deg: 1.0}}\ncontrollers:"),
                               "plant.platform_motion.yaw_deg", "unknown key"),
}


@pytest.mark.parametrize("case", sorted(BROKEN_TCP))
def test_a_broken_new_section_names_file_line_and_field(tmp_path, case):
    (old, new), field, reason = BROKEN_TCP[case]
    assert old in TCP_BASE
    path = tmp_path / "broken_tcp.yaml"
    path.write_text(TCP_BASE.replace(old, new, 1))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:") and f": {field}: " in message and reason in message, message


def test_tcp_error_needs_tcp_waypoints(tmp_path):
    path = tmp_path / "no_tcp.yaml"
    path.write_text(BASE + "duration_s: 8.0\n" + "metrics: [tcp_error_max_mm]\n")
    path.write_text(path.read_text().replace("metrics: [rmse_deg]\n", ""))
    with pytest.raises(ScenarioError, match=r"metrics\[0\]: tcp_error_max_mm measures the TCP against"):
        load_scenario(path)


def _bind(text: str, variant_path: Path, tmp_path):
    from vdc_compose.sim.scenario_run import bind
    from vdc_compose.variant import load_variant

    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return bind(load_scenario(path), load_variant(variant_path))


BIND_MISTAKES = {
    "settling_of_a_missing_joint": ("metrics: [tcp_error_rms_mm]", "metrics: [{settling_time: wrist_roll}]",
                                    "metrics[0].settling_time", "joint 'wrist_roll' is not a joint"),
    "solve_a_missing_joint": ("solve: [lift, tilt]", "solve: [lift, telescope]", "references.tcp_waypoints.solve",
                              "joint 'telescope' is not a joint"),
    "sine_on_a_missing_joint": ("controllers:", "  sines: [{joint: boom, amplitude: 0.1, frequency_hz: 0.5}]\n"
                                "controllers:", "references.sines[0].joint", "joint 'boom' is not a joint"),
    "friction_of_a_missing_actuator": ("controllers:", "plant: {machine: {friction: {boom_cylinder: "
                                       "{coulomb_positive: 1.0}}}}\ncontrollers:",
                                       "plant.machine.friction.boom_cylinder", "is not an actuator"),
    "a_tcp_on_a_joint_space_variant": ("solve: [lift, tilt]", "solve: [lift, tilt]", "references.tcp_waypoints",
                                       "has no Cartesian reference"),
}


@pytest.mark.parametrize("case", sorted(BIND_MISTAKES))
def test_names_the_variant_lacks_in_the_new_sections(tmp_path, case):
    old, new, field, reason = BIND_MISTAKES[case]
    text = TCP_BASE.replace(old, new, 1)
    if case != "a_tcp_on_a_joint_space_variant":  # the flagship has no TCP of its own: give one
        text += "tcp: {link: tilt_boom, offset: [1.6, 0.0, 0.0]}\n"
    with pytest.raises(ScenarioError) as caught:
        _bind(text, REPO / "variants" / "hiab033_arm.yaml", tmp_path)
    message = str(caught.value)
    assert f": {field}: " in message and reason in message, message


def test_tcp_waypoints_reach_their_targets_through_inverse_kinematics(tmp_path):
    """A joint-space controller gets the joint positions whose TCP is at every waypoint."""
    from vdc_compose.sim.scenario_run import _joint_reference_from_tcp

    text = TCP_BASE + "tcp: {link: tilt_boom, offset: [1.6, 0.0, 0.0]}\ninitial_q: {lift: 0.3, tilt: -1.2}\n"
    bound = _bind(text, REPO / "variants" / "hiab033_arm.yaml", tmp_path)
    x0 = bound.kinematics.positions(bound.q0[None, :])[0]
    reference = _joint_reference_from_tcp(bound, load_scenario(tmp_path / "scenario.yaml"), x0)
    for t, offset in ((0.5, (0.0, 0.0, 0.0)), (6.0, (0.2, 0.0, 0.1))):
        q = reference(t)[0]
        np.testing.assert_allclose(bound.kinematics.positions(q[None, :])[0], x0 + np.array(offset), atol=1e-8)
    assert reference(6.0)[0][0] == bound.q0[0]  # slew is not solved for: it holds


def test_an_initial_tcp_is_solved_with_the_load_hanging(tmp_path):
    """anti_sway's start: the gripper's centre of mass at (3.4, ., -0.3), the chain at rest."""
    from vdc_compose.sim.scenario_run import bind
    from vdc_compose.variant import load_variant

    variant = load_variant(REPO / "variants" / "hiab033_grapple.yaml")
    bound = bind(load_scenario(shipped_scenarios()["anti_sway_1_8s"]), variant)
    np.testing.assert_allclose(bound.kinematics.positions(bound.q0[None, :])[0][[0, 2]], [3.4, -0.3], atol=1e-9)
    again = bound.kinematics.hanging(bound.q0)
    np.testing.assert_allclose(again, bound.q0, atol=1e-12)  # the passive joints already hang at rest


def test_sines_add_to_the_joint_reference(tmp_path):
    text = BASE + "duration_s: 8.0\n"
    text = text.replace("controllers:", "  sines: [{joint: tilt, amplitude: 0.05, frequency_hz: 0.5, start_s: 1.0}]\n"
                        "controllers:")  # fmt: skip
    bound = _bind(text, REPO / "variants" / "hiab033_arm.yaml", tmp_path)
    plain = bound.reference.base
    for t in (0.5, 1.5, 6.0):
        q, dq, ddq = bound.reference(t)
        q0, dq0, ddq0 = plain(t)
        phase = math.pi * max(t - 1.0, 0.0)
        assert q[2] - q0[2] == pytest.approx(0.05 * math.sin(phase) if t >= 1.0 else 0.0, abs=1e-15)
        assert dq[2] - dq0[2] == pytest.approx(0.05 * math.pi * math.cos(phase) if t >= 1.0 else 0.0, abs=1e-15)
        assert q[1] == q0[1]


def test_machine_values_change_the_plant_only(tmp_path):
    """Supply pressure, valve dynamics and friction of the simulated machine; the variant (the
    controller's model) is unchanged."""
    from vdc_compose.sim.scenario_run import machine_variant
    from vdc_compose.variant import load_variant

    path = tmp_path / "machine.yaml"
    path.write_text(BASE + "duration_s: 8.0\nplant:\n  machine:\n    supply_pressure: 18.0e6\n"
                    "    valves: {natural_frequency: 12.0}\n"
                    "    friction: {lift_cylinder: {coulomb_positive: 900.0}}\n")  # fmt: skip
    variant = load_variant(REPO / "variants" / "hiab033_arm.yaml")
    machine = machine_variant(load_scenario(path), variant)
    assert machine.hydraulics.supply_pressure == 18.0e6 and variant.hydraulics.supply_pressure == 20.0e6
    assert {a.valve.natural_frequency for a in machine.actuators} == {12.0}
    lift = {a.name: a for a in machine.actuators}["lift_cylinder"]
    assert lift.cylinder.friction.coulomb_positive == 900.0 and lift.cylinder.friction.coulomb_negative == 4000.0
    assert {a.name: a for a in variant.actuators}["lift_cylinder"].cylinder.friction.coulomb_positive == 4000.0
    from vdc_compose.sim.compiled_plant import make_arm_plant

    plant = make_arm_plant(machine, None, "python")  # what the simulated machine is built from
    assert plant.supply == 18.0e6
    assert [a.spool_omega for a in plant.actuators] == [2 * math.pi * 12.0] * 3
    assert {a.name: a for a in plant.actuators}["lift_cylinder"].coulomb == 0.5 * (900.0 + 4000.0)


def test_every_shipped_scenario_is_a_file_and_the_python_copies_are_gone():
    import importlib.util

    every = {"arm_tracking", "wrist_fixed_tip", "wrist_moving_tip", "lift_and_slew", "floating_base_waves",
             "anti_sway_1_8s", "anti_sway_1_6s", "backlash_3s", "backlash_6s", "hsea_stiff_contact",
             "hsea_soft_contact"}  # fmt: skip
    assert every <= set(shipped_scenarios())
    assert importlib.util.find_spec("vdc_compose.sim.scenarios") is None  # no Python scenarios left


def test_plots_show_the_vdc_error_on_a_log_scale_valves_pressures_and_what_each_run_is():
    """An error 100x smaller than the baseline's stays readable (log axis); every actuator has
    its valve command and chamber pressures; the legends say what each controller is."""
    from vdc_compose.sim import report
    from vdc_compose.sim.closed_loop import Trace
    from vdc_compose.sim.result import ScenarioResult

    time = np.arange(0.0, 2.0, 0.001)
    q_d = np.column_stack([0.1 * np.sin(time)])
    result = ScenarioResult("demo", "demo_crane")
    for name, error in (("vdc", 1e-4), ("p_baseline", 1e-2)):
        pressures = np.column_stack([np.full(time.size, 8e6), np.full(time.size, 3e6)])
        result.runs[name] = Trace(time, q_d - error, q_d, np.column_stack([0.3 * np.cos(time)]), pressures,
                                  np.zeros(time.size), ["raise"], ["raise_cylinder"])  # fmt: skip
    result.legends = {"vdc": "vdc: composed VDC", "p_baseline": "p_baseline: joint P control, k_p 5 each"}
    figures = report.figures(result)
    top, bottom = figures["error_raise.png"].axes
    assert bottom.get_yscale() == "log"
    assert {t.get_text() for t in top.get_legend().get_texts()} >= set(result.legends.values())
    command, chambers = figures["valves_raise_cylinder.png"].axes
    assert {t.get_text() for t in command.get_legend().get_texts()} == set(result.legends.values())
    assert len(chambers.lines) == 4 and chambers.lines[0].get_ydata()[0] == pytest.approx(80.0)  # bar


def test_joint_waypoints_for_a_cartesian_variant_are_refused_before_any_work():
    from vdc_compose.sim.scenario_run import bind
    from vdc_compose.variant import load_variant

    variant = load_variant(REPO / "variants" / "hiab033_floating.yaml")
    with pytest.raises(ScenarioError, match=r"lift_and_slew.yaml:\d+: references.joint_waypoints: variant "
                       "'hiab033_floating' follows TCP references"):  # fmt: skip
        bind(load_scenario(shipped_scenarios()["lift_and_slew"]), variant)


def test_absolute_tcp_waypoints_keep_what_is_not_given(tmp_path):
    """Absolute waypoints: a coordinate no waypoint has given yet is the start TCP's."""
    text = TCP_BASE.replace("relative: true", "relative: false").replace("{t: 3.0, p: {x: 0.2, z: 0.1}}",
                                                                         "{t: 3.0, p: {z: 0.1}}")  # fmt: skip
    text = text.replace("solve: [lift, tilt]", "solve: [lift]") + "tcp: {link: tilt_boom, offset: [1.6, 0.0, 0.0]}\n"
    plan = _bind(text, REPO / "variants" / "hiab033_arm.yaml", tmp_path).tcp
    x0 = np.array([3.0, 0.5, 1.0])
    start, hold, last = plan.absolute(x0)
    assert start.tolist() == hold.tolist() == [3.0, 0.5, 1.0] and last.tolist() == [3.0, 0.5, 0.1]
    assert plan.moves(2, x0) == (1.0, pytest.approx(-0.9), 0.1) and plan.moves(0, x0) is None


def test_the_tip_baseline_needs_tcp_waypoints_and_a_cartesian_variant(tmp_path):
    """P-I's tip baseline (kind p_tip_baseline) on joint waypoints, or on a variant without a
    Cartesian TCP, is refused at bind time with file, line and field."""
    text = BASE.replace("controllers: [vdc, p_baseline]", "controllers: [vdc, {kind: p_tip_baseline, name: tip}]")
    text += "duration_s: 8.0\n"
    assert text != BASE
    with pytest.raises(ScenarioError, match=r"controllers\[1\]: run 'tip': the tip baseline follows TCP waypoints"):
        _bind(text, REPO / "variants" / "hiab033_arm.yaml", tmp_path)
    text = TCP_BASE + "tcp: {link: tilt_boom, offset: [1.6, 0.0, 0.0]}\n"
    text = text.replace("controllers: [vdc]", "controllers: [vdc, {kind: p_tip_baseline, name: tip}]")
    with pytest.raises(ScenarioError, match=r"run 'tip': the tip baseline takes its TCP from a Cartesian reference"):
        _bind(text, REPO / "variants" / "hiab033_arm.yaml", tmp_path)
