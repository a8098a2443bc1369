"""The geared plant with a true backlash gap (sim/gear_backlash.py): the dead zone, the
coasting joint inside an open gap, the rigid limit, RK4 convergence, and the
backlash scenario files (scenarios/backlash_*.yaml) against the baseline without
compensation, on the shipped variant and on one written here."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("pinocchio")

import yaml  # noqa: E402
from conftest import REPO, VARIANTS  # noqa: E402

from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS, GearBacklashPlant  # noqa: E402
from vdc_compose.sim.plant import ArmPlant, PlantOptions  # noqa: E402

BACKLASH = VARIANTS / "hiab033_backlash.yaml"
Q0 = [0.0, 0.3, -1.2]
SLEW = 0  # joint and actuator index of the slew


@pytest.fixture(scope="module")
def variant():
    from vdc_compose.variant import load_variant

    return load_variant(BACKLASH)


def sine_commands(t):
    return np.array([0.3 * math.sin(2 * math.pi * t), 0.2 * math.sin(3 * t), -0.2 * math.sin(5 * t)])


def open_loop(plant, seconds=1.0, commands=sine_commands):
    state = plant.initial_state(Q0)
    for k in range(int(round(seconds * 1000))):
        state = plant.step(state, commands(k * 1e-3), 1e-3)
    return state


def test_mesh_torque_is_a_dead_zone(variant):
    o = PlantOptions()
    plant = GearBacklashPlant(variant, o)
    half = o.backlash_true / 2
    for delta in np.linspace(-0.999 * half, 0.999 * half, 11):
        assert plant.mesh_torque(delta, 5.0) == 0.0  # inside the gap: nothing, whatever the rate
    assert plant.mesh_torque(half + 1e-4, 0.0) == pytest.approx(o.backlash_stiffness * 1e-4)
    assert plant.mesh_torque(-half - 1e-4, 0.0) == pytest.approx(-o.backlash_stiffness * 1e-4)
    pushing = o.backlash_stiffness * 1e-4 + o.backlash_damping * 0.01
    assert plant.mesh_torque(half + 1e-4, 0.01) == pytest.approx(pushing)
    # separating fast: the damper would pull, the mesh does not
    assert plant.mesh_torque(half + 1e-6, -10.0) == 0.0
    assert plant.mesh_torque(-half - 1e-6, 10.0) == 0.0


def test_open_gap_joint_coasts_while_the_rack_moves_freely(variant):
    """Gap open, no gravity about the vertical slew axis: the slew has no acceleration
    (it coasts at its velocity), and the rack accelerates by its own piston force alone,
    u_p f / (m u_p^2); integrated over 0.2 s the slew angle is q0 + w0 t. Without the gripper:
    its centre of mass off the boom's axis loads lift and tilt centrifugally, their deflection
    changes the slew's inertia and so its speed (by 3e-9 rad/s here)."""
    bare = variant.model_copy(update={"tool": None})
    plant = GearBacklashPlant(bare, PlantOptions(backlash_true=0.2, substeps=BACKLASH_SUBSTEPS))
    state = plant.initial_state(Q0)
    n = plant.n
    i, inertia = plant.racks[SLEW]
    w0 = 0.02
    state[n + SLEW] = w0
    state[i + 1] = -0.05  # rack moving the other way inside the gap
    state[2 * n + 0], state[2 * n + 1] = 8.0e6, 5.0e6  # chamber pressures push the rack
    d = plant.derivatives(state, np.zeros(3))
    assert abs(d[n + SLEW]) < 1e-9
    a = plant.actuators[SLEW]
    x, jac = a.position(state[i])
    force, _ = plant.cylinder(SLEW, state, 0.0, x, jac * state[i + 1])
    assert d[i + 1] == pytest.approx(jac * force / inertia, rel=1e-12)
    assert d[i] == state[i + 1]
    # coasting over 0.2 s with the valve driving the rack to and fro
    state = plant.initial_state(Q0)
    state[n + SLEW] = w0
    racks = []
    for k in range(200):
        state = plant.step(state, np.array([0.5 * math.sin(20 * k * 1e-3), 0.0, 0.0]), 1e-3)
        racks.append(state[i] - state[SLEW])
        assert abs(state[i] - state[SLEW]) < 0.1  # still inside the gap
    assert state[SLEW] == pytest.approx(Q0[SLEW] + w0 * 0.2, abs=1e-9)
    assert state[n + SLEW] == pytest.approx(w0, abs=1e-9)
    assert np.ptp(racks) > 0.01  # the rack really moved relative to the joint


def test_closed_gap_tends_to_the_rigid_transmission(variant):
    """With no gap the geared plant is the rigid ArmPlant plus the mesh compliance (in series
    with the oil column, about 10 % softer) and the rack's inertia (0.12 kg m^2 against
    2 387 kg m^2 of the slew with the gripper): a slew driven out and back by the valve follows the rigid
    plant's path to within 3 % of its travel."""
    options = PlantOptions(backlash_true=0.0, substeps=BACKLASH_SUBSTEPS)

    def path(plant):
        state, q = plant.initial_state(Q0), []
        for k in range(1000):
            state = plant.step(state, np.array([0.8 if k < 600 else -0.8, 0.0, 0.0]), 1e-3)
            q.append(state[SLEW])
        return np.array(q)

    geared, rigid = path(GearBacklashPlant(variant, options)), path(ArmPlant(variant, options))
    assert np.ptp(rigid) > 0.3
    assert np.abs(geared - rigid).max() < 0.03 * np.ptp(rigid)


@pytest.mark.slow  # 4 open-loop seconds at 140 substeps; the arm's RK4 convergence is in the default run
def test_rk4_substeps_converge_with_backlash(variant):
    """Open-loop valve excitation through the gap for 1 s: the scenarios' step (20 RK4
    substeps, 0.05 ms) is within 1e-5 rad of an 80-substep reference, and halving the step
    shrinks the error by more than 4x. (10 substeps were 1e-4 rad off: the rack alone,
    15 kg in its stiff zero-speed friction band, needs the finer step.)"""
    results = {s: open_loop(GearBacklashPlant(variant, PlantOptions(substeps=s))) for s in (BACKLASH_SUBSTEPS, 40, 80)}
    reference = results[80]
    n = results[80].size
    errors = {s: np.abs(results[s][[0, 1, 2, n - 2]] - reference[[0, 1, 2, n - 2]]).max() for s in results}
    assert errors[BACKLASH_SUBSTEPS] < 1e-5
    assert errors[40] < errors[BACKLASH_SUBSTEPS] / 4


MODULES = VARIANTS / "modules"
# hiab033_backlash with names no shipped file uses: the slew joint is called swing, its drive swing_drive
YARD_CRANE = f"""
name: yard_crane_b2
description: a test crane whose geared slew joint is called swing
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: 20.0e6, tank_pressure: 0.0}}
control: {{rate_hz: 1000.0, force_derivative_filter_hz: 8.0}}
links:
  - include: {MODULES}/links/hiab033_column.yaml
    joint: {{name: swing}}
  - include: {MODULES}/links/hiab033_lift_boom.yaml
  - include: {MODULES}/links/hiab033_tilt_boom.yaml
actuators:
  - include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml
    name: swing_drive
    joint: swing
    backlash:
      inverse_slope: 1.0
      right_offset: 0.0
      left_offset: 0.0
      lower: [0.9, 0.0, -0.01]
      upper: [1.1, 0.01, 0.0]
      jump_gain: 0.0005
      adaptation: {{enabled: true, rate: 1.0e-2}}
  - include: {MODULES}/actuators/hiab033_lift_cylinder.yaml
  - include: {MODULES}/actuators/hiab033_tilt_cylinder.yaml
"""


def short_backlash_scenario(folder, joint: str = "swing"):
    """scenarios/backlash_3s.yaml as shipped (plant, controllers, metrics, acceptance), its joint
    renamed, cut to one move: 0 -> 10 deg in a 1.5 s ramp, a 1.5 s hold (the last second measured)."""
    text = (REPO / "scenarios" / "backlash_3s.yaml").read_text().replace("slew", joint)
    data = yaml.safe_load(text)
    points = data["references"]["joint_waypoints"]["points"][:3]
    points[2]["t"] = 2.0
    data.update(name="backlash_short", duration_s=3.5)
    data["references"]["joint_waypoints"]["points"] = points
    path = folder / "backlash_short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("ramp", [3.0, 6.0])
def test_the_shipped_files_write_out_the_p_ii_slew_cycles(ramp):
    """scenarios/backlash_<ramp>s.yaml binds to the same reference, start and steady-state
    windows as the cycles built in code (sim/backlash_cycles.py): four cycles of 0, 10, 0, -10 deg."""
    from vdc_compose.scenario import load_scenario
    from vdc_compose.sim.backlash_cycles import backlash_reference
    from vdc_compose.sim.scenario_run import bind
    from vdc_compose.sim.window_metrics import hold_windows
    from vdc_compose.variant import load_variant

    scenario = load_scenario(REPO / "scenarios" / f"backlash_{ramp:g}s.yaml")
    bound = bind(scenario, load_variant(BACKLASH))
    reference, duration, windows, q0 = backlash_reference(ramp, 4)
    assert scenario.duration_s == duration and np.array_equal(bound.q0, q0)
    assert len(bound.reference.segments) == len(reference.segments) == 16
    for mine, theirs in zip(bound.reference.segments, reference.segments):
        assert (mine.start, mine.end) == (theirs.start, theirs.end)
        assert np.array_equal(mine.origin, theirs.origin) and np.array_equal(mine.target, theirs.target)
    assert hold_windows(bound.reference.segments, scenario.duration_s, 1.0) == windows


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """The shortened backlash scenario file on the crane written here, through the pipeline."""
    from vdc_compose.pipeline import simulate

    folder = tmp_path_factory.mktemp("yard_crane")
    (folder / "yard_crane_b2.yaml").write_text(YARD_CRANE)
    return simulate(folder / "yard_crane_b2.yaml", short_backlash_scenario(folder)).result


def test_backlash_short_run_measures_the_gap(short_run):
    """The names bind on a variant written here (joint swing) and the file's acceptance holds:
    without compensation the slew stops short by more than an encoder count; the estimates
    stay within their projection bounds; the compensated run is below the baseline on both errors."""
    m = short_run.metrics
    assert short_run.variant == "yard_crane_b2" and list(short_run.runs) == ["compensated", "baseline"]
    assert len(short_run.acceptance) == 5 and all(short_run.acceptance.values()), short_run.acceptance
    assert "baseline.steady_state_error_deg > 360 / 16384" in short_run.acceptance
    assert m["steady_state_error_deg.baseline"] > 360 / 16384
    assert m["backlash_true"] == PlantOptions().backlash_true
    assert 0.9 <= m["theta_bc_final.inverse_slope"] <= 1.1
    assert 0.0 <= m["theta_bc_final.right_offset"] <= 0.01 and -0.01 <= m["theta_bc_final.left_offset"] <= 0.0
    assert m["rmse_deg.compensated.swing"] < min(0.2, m["rmse_deg.baseline.swing"])
    assert m["steady_state_error_deg.compensated"] < m["steady_state_error_deg.baseline"]
    # switching the inverse off changes the run
    assert m["steady_state_error_deg.compensated"] != m["steady_state_error_deg.baseline"]
    assert {"gear_deflection", "theta_bc"} <= set(short_run.series)


@pytest.mark.xfail(strict=True, reason="one 0 -> 10 deg move: the offsets have learned from one forward move "
                   "only, steady state 0.0422 vs 0.1075 deg (0.39x); the four-cycle files and their last cycle: "
                   "tests/test_p2_backlash.py, docs/results.md")  # fmt: skip
def test_backlash_compensation_meets_the_acceptance_ratio(short_run):
    m = short_run.metrics
    assert m["steady_state_error_deg.compensated"] <= 0.2 * m["steady_state_error_deg.baseline"]


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["backlash_6s", "backlash_3s"])
def test_backlash_scenario_matches_golden(tmp_path, scenario):
    """The four-cycle runs against tests/golden/<scenario> (simulate --check)."""
    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "simulate", str(BACKLASH), "--scenario", scenario,
         "-o", str(tmp_path / "out"), "--check"],
        cwd=REPO, capture_output=True, text=True, timeout=3600,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    metrics = json.loads((tmp_path / "out" / "summary.json").read_text())["metrics"]
    for name in ("steady_state_error_deg.compensated", "steady_state_error_deg.baseline", "backlash_true",
                 "theta_bc_final.right_offset"):  # fmt: skip
        assert name in metrics
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    # every acceptance line of the file was evaluated (a fixed count went stale when one was added)
    from vdc_compose.scenario import load_scenario, shipped_scenarios

    lines = load_scenario(shipped_scenarios()[scenario]).acceptance
    assert summary["accepted"] is True and len(summary["acceptance"]) == len(lines) >= 4, summary["acceptance"]
    for name in ("summary.json", "trace.csv", "error_slew.png", "theta_bc.png", "gear_deflection.png"):
        assert (tmp_path / "out" / name).is_file()
