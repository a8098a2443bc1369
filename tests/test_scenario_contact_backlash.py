"""Scenario fields of the gear-backlash and HSEA contact experiments: mistakes in them are named
by file, line and field (exit 2, nothing written), when the file is loaded or when it is bound to
a variant that lacks what they need; the windowed metrics against hand-computed values."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vdc_compose.scenario import ScenarioError, load_scenario

REPO = Path(__file__).resolve().parents[1]
ARM = REPO / "variants" / "hiab033_arm.yaml"
HSEA = REPO / "variants" / "hsea_1dof.yaml"

HEAD = """name: broken
duration_s: 4.0
references:
  joint_waypoints:
    points:
      - {t: 0.0, q: {JOINT: 0.1}}
      - {t: 2.0, q: {JOINT: 0.2}}
"""

# at load: (text after the head, field, reason)
AT_LOAD = {
    "negative_gap": (
        "plant:\n  model: gear_backlash\n  backlash: {gap: -0.001}\ncontrollers: [vdc]\nmetrics: [rmse_deg]\n",
        "plant.backlash.gap",
        "greater than or equal to 0",
    ),
    "unknown_controller_kind": (
        "controllers:\n  - vdc\n  - {kind: linaer, name: lin}\nmetrics: [rmse_deg]\n",
        "controllers[1]",
        "kind (vdc, p_baseline, p_tip_baseline, linear)",
    ),
    "wall_on_the_arm_plant": (
        "plant:\n  wall: {position: 0.3, stiffness: 2.0e7}\ncontrollers: [vdc]\nmetrics: [rmse_deg]\n",
        "plant.wall",
        "needs plant model hsea, not arm",
    ),
    "gap_on_the_hsea_plant": (
        "plant: {model: hsea, backlash: {gap: 0.001}}\ncontrollers: [vdc]\nmetrics: [rmse_deg]\n",
        "plant.backlash",
        "needs plant model gear_backlash",
    ),
    "wall_without_stiffness": (
        "plant: {model: hsea, wall: {position: 0.3}}\ncontrollers: [vdc]\nmetrics: [rmse_deg]\n",
        "plant.wall.stiffness",
        "required field is missing",
    ),
    "ratio_of_an_unknown_metric": (
        "plant: {model: hsea, wall: {position: 0.3, stiffness: 2.0e5}}\ncontrollers:\n  - vdc\n"
        "  - {kind: vdc, name: stiff}\nmetrics:\n  - {force: obstacle, label: peak_force_n}\n"
        "  - {ratio: peak_contact_force_n, of: vdc, over: stiff}\n",
        "metrics[1].ratio",
        "'peak_contact_force_n' is not a metric a ratio can compare here",
    ),
    "two_ratios_of_the_same_runs": (
        "plant: {model: hsea, wall: {position: 0.3, stiffness: 2.0e5}}\ncontrollers:\n  - vdc\n"
        "  - {kind: vdc, name: stiff}\nmetrics:\n  - {force: obstacle, label: peak_force_n}\n"
        "  - {force: obstacle, statistic: mean, label: mean_force_n}\n"
        "  - {ratio: peak_force_n, of: vdc, over: stiff}\n  - {ratio: mean_force_n, of: vdc, over: stiff}\n",
        "metrics[3]",
        "a second ratio of 'vdc' over 'stiff' (metrics[2] is the first): both would be written as ratio.vdc_over_stiff",
    ),
    "learned_of_a_missing_run": (
        "controllers: [vdc]\nmetrics:\n  - {learned: theta_hat.backlash_slew, run: compensated, label: theta_bc}\n",
        "metrics[0].run",
        "'compensated' is not a run",
    ),
    "unknown_force": (
        "plant: {model: hsea, wall: {position: 0.3, stiffness: 2.0e5}}\ncontrollers: [vdc]\n"
        "metrics:\n  - {force: wall_pressure}\n",
        "metrics[0].force",
        "Input should be 'obstacle', 'spring_estimate' or 'estimate_error'",
    ),
    "backlash_true_without_a_gap": (
        "controllers: [vdc]\nmetrics: [rmse_deg, backlash_true]\n",
        "metrics[1]",
        "backlash_true is the gap of the gear_backlash plant",
    ),
}


def _write(tmp_path: Path, body: str, joint: str = "lift") -> Path:
    path = tmp_path / "broken.yaml"
    path.write_text(HEAD.replace("JOINT", joint) + body)
    return path


def _names_its_line(path: Path, message: str, field: str) -> bool:
    """The line the message names holds a key of the field's path, or is the list item."""
    line = path.read_text().split("\n")[int(message.split(":")[1]) - 1]
    keys = [part.split("[")[0] for part in field.split(".")]
    return any(key in line for key in keys) or line.lstrip().startswith("- ")


@pytest.mark.parametrize("case", sorted(AT_LOAD))
def test_a_mistake_in_the_new_fields_names_file_line_and_field(tmp_path, case):
    body, field, reason = AT_LOAD[case]
    path = _write(tmp_path, body)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:") and f": {field}: " in message and reason in message, message
    assert _names_its_line(path, message, field), message


# when bound to a variant: (variant, joint of the head, text after the head, field, reason)
AT_BIND = {
    "wall_on_an_arm": (
        ARM, "lift", "plant: {model: hsea, wall: {position: 0.3, stiffness: 2.0e7}}\ncontrollers: [vdc]\n"
        "metrics: [rmse_deg]\n", "plant.wall", "series elastic cylinder on a prismatic joint; 'hiab033_arm' has none",
    ),
    "gear_plant_on_the_rig": (
        HSEA, "load", "plant: {model: gear_backlash}\ncontrollers: [vdc]\nmetrics: [rmse_deg]\n", "plant.model",
        "needs a rack-and-pinion actuator with rack_mass > 0; 'hsea_1dof' has none",
    ),
    "backlash_switch_without_an_inverse": (
        ARM, "lift", "controllers:\n  - vdc\n  - {kind: vdc, name: plain, backlash_inverse: false}\n"
        "metrics: [rmse_deg]\n", "controllers[1].backlash_inverse",
        "'hiab033_arm' has no backlash inverse to switch off",
    ),
    "linear_baseline_on_an_arm": (
        ARM, "lift", "controllers:\n  - vdc\n  - {kind: linear, name: linear}\nmetrics: [rmse_deg]\n",
        "controllers[1]", "P-V controller of a series elastic actuator; 'hiab033_arm' has none",
    ),
    "force_metric_on_the_arm_plant": (
        ARM, "lift", "controllers: [vdc]\nmetrics:\n  - {force: obstacle}\n", "metrics[0]",
        "need the hsea plant with a wall",
    ),
    "steady_state_error_of_a_missing_joint": (
        HSEA, "load", "plant: {model: hsea}\ncontrollers: [vdc]\nmetrics:\n  - {steady_state_error: slew}\n",
        "metrics[0].steady_state_error", "joint 'slew' is not a joint of variant 'hsea_1dof'",
    ),
    "arm_mismatch_on_the_rig": (
        HSEA, "load", "plant: {model: hsea, options: {mass_scale: 1.1}}\ncontrollers: [vdc]\nmetrics: [rmse_deg]\n",
        "plant.options.mass_scale", "the hsea plant has no such option",
    ),
    "library_metric_on_a_missing_joint": (
        HSEA, "load", "plant: {model: hsea}\ncontrollers: [vdc]\nmetrics:\n  - {metric: rmse_deg, joints: [slew]}\n",
        "metrics[0].joints[0]", "joint 'slew' is not a joint of variant 'hsea_1dof'",
    ),
    "per_run_mismatch_on_the_rig": (
        HSEA, "load", "plant: {model: hsea}\ncontrollers:\n  - vdc\n"
        "  - {kind: vdc, name: heavy, plant: {mass_scale: 1.1}}\nmetrics: [rmse_deg]\n",
        "controllers[1].plant", "the hsea plant takes no per-run plant options",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(AT_BIND))
def test_new_fields_that_do_not_fit_the_variant_name_file_line_and_field(tmp_path, case):
    from vdc_compose.sim.scenario_run import bind
    from vdc_compose.variant import load_variant

    variant_path, joint, body, field, reason = AT_BIND[case]
    path = _write(tmp_path, body, joint)
    scenario = load_scenario(path)
    with pytest.raises(ScenarioError) as caught:
        bind(scenario, load_variant(variant_path))
    message = str(caught.value)
    assert message.startswith(f"{path}:") and f": {field}: " in message and reason in message, message
    assert _names_its_line(path, message, field), message


def test_cli_wall_on_an_arm_is_exit_2_and_nothing_is_written(tmp_path):
    path = _write(tmp_path, AT_BIND["wall_on_an_arm"][2])
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(ARM), "--scenario", str(path),
                             "-o", str(out)], capture_output=True, text=True, cwd=REPO, timeout=300)  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert f"{path}:8: plant.wall: " in result.stderr and "Traceback" not in result.stderr
    assert not out.exists()


def test_the_schema_lists_the_new_fields():
    from vdc_compose.scenario.schema import Scenario

    text = str(Scenario.model_json_schema())
    for name in ("GearBacklash", "ContactWall", "LinearBaseline", "SteadyStateError", "ForceMetric",
                 "FreeSpaceError", "Learned", "backlash_inverse", "gear_backlash", "hsea"):  # fmt: skip
        assert name in text, name


# -- the windowed metrics by hand ----------------------------------------------------------


def _trace(q_d, q, wall=None, estimate=None):
    from vdc_compose.sim.closed_loop import Trace

    time = np.arange(len(q)) * 0.1
    signals = {} if wall is None else {"wall_force": np.asarray(wall, float), "f_e.x": np.asarray(estimate, float)}
    return Trace(time, np.asarray(q, float)[:, None], np.asarray(q_d, float)[:, None], np.zeros((len(q), 1)),
                 np.zeros((len(q), 2)), np.zeros(len(q)), ["x"], ["a"], ("x",), signals)  # fmt: skip


def test_hold_windows_are_the_end_of_every_hold():
    from vdc_compose.sim.trajectories import PointToPoint
    from vdc_compose.sim.window_metrics import hold_windows

    reference = PointToPoint.through([[0.0], [1.0], [0.0]], [(0.5, 3.5), (5.5, 8.5)])
    assert hold_windows(reference.segments, 10.5, 1.0) == [(4.5, 5.5), (9.5, 10.5)]
    assert hold_windows(reference.segments, 9.0, 1.0) == [(4.5, 5.5), (8.5, 9.0)]  # a hold shorter than the window


def test_steady_state_error_and_forces_by_hand():
    from vdc_compose.sim import window_metrics as w

    trace = _trace(q_d=[0.0] * 6, q=[0.0, 0.001, -0.003, 0.002, 0.0, 0.004], wall=[0, 0, 5, 9, 3, 0],
                   estimate=[0, 1, 4, 10, 3, 1])  # fmt: skip
    windows = [(0.1, 0.3), (0.3, 0.6)]  # rows 1-2 and rows 3-5
    assert w.steady_state_error(trace, 0, windows, prismatic=True) == pytest.approx(1e3 * (0.002 + 0.002) / 2)
    assert w.steady_state_error(trace, 0, windows, prismatic=True, signed=True) == pytest.approx(
        1e3 * ((0.003 - 0.001) / 2 + (-0.006 / 3)) / 2)  # fmt: skip
    assert w.steady_state_error(trace, 0, windows, prismatic=True, combine="max") == pytest.approx(2.0)
    assert w.steady_state_error(trace, 0, windows, prismatic=False, last=1) == pytest.approx(np.degrees(0.002))
    assert w.force(trace, "obstacle", "f_e.x", "peak") == 9.0
    assert w.force(trace, "spring_estimate", "f_e.x", "mean", (0.2, 0.5)) == pytest.approx(17 / 3)
    assert w.force(trace, "estimate_error", "f_e.x", "mean") == pytest.approx(4 / 6)


def test_free_space_error_before_and_after_the_contact():
    from vdc_compose.sim import window_metrics as w
    from vdc_compose.sim.trajectories import PointToPoint

    # approach 0.1 -> 0.5 (wall at 0.3) during 0.1-0.4 s, back during 0.6-0.9 s
    reference = PointToPoint.through([[0.1], [0.5], [0.1]], [(0.1, 0.4), (0.6, 0.9)])
    q_d = [0.1, 0.1, 0.3, 0.5, 0.5, 0.5, 0.5, 0.4, 0.2, 0.1, 0.1, 0.1]
    q = [0.1, 0.09, 0.28, 0.31, 0.31, 0.31, 0.31, 0.305, 0.19, 0.1, 0.1, 0.5]
    wall = [0, 0, 0, 5, 5, 5, 5, 1, 0, 0, 0, 0]
    approach, back = w.free_space_error(_trace(q_d, q, wall, wall), 0, reference.segments, 0.3, 0.0, True)
    assert approach == pytest.approx(20.0)  # rows 0-2, before the first contact at 0.3 s
    assert back == pytest.approx(10.0)  # rows 8-9: off the wall, reference left of it, until 0.9 s (row 11 not)
