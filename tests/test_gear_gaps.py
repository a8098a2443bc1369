"""Gear gaps on named joints (``plant: {model: gear_backlash, backlash: {joints: ...}}``): the
gap follows the actuators' kinds (any geared kind: a rack and pinion and a helical rotary
actuator here), not the joints' names; Python and compiled plants agree on a variant written
here; a scenario naming a joint without a gear, or a gear without a drive inertia, is refused
naming the field."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from conftest import VARIANTS  # noqa: E402

from vdc_compose.sim.plant import PlantOptions  # noqa: E402

MODULES = VARIANTS / "modules"
# A turntable (rack and pinion, joint "turn") carrying a helical rotary head (joint "twist"):
# names the shipped scenarios never use.
TURNTABLE = f"""\
name: turntable_twist
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: 20.0e6, tank_pressure: 0.0}}
control: {{rate_hz: 1000.0}}
links:
  - name: table
    parent: base
    joint:
      name: turn
      type: revolute
      axis: [0.0, 0.0, 1.0]
      origin: {{xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}}
      limits: {{lower: -3.0, upper: 3.0, velocity: 0.5, effort: 60000.0}}
    inertial: {{mass: 180.0, com: [0.05, 0.0, 0.55], inertia: [[12.0, 0, 0], [0, 12.0, 0], [0, 0, 4.5]]}}
  - name: head
    parent: table
    joint:
      name: twist
      type: revolute
      axis: [1.0, 0.0, 0.0]
      origin: {{xyz: [0.5, 0.0, 1.0], rpy: [0.0, 0.0, 0.0]}}
      limits: {{lower: -3.0, upper: 3.0, velocity: 1.5, effort: 7000.0}}
    inertial: {{mass: 60.0, com: [0.1, 0.0, 0.2], inertia: [[0.8, 0, 0], [0, 1.2, 0], [0, 0, 1.2]]}}
actuators:
  - name: turn_drive
    kind: rack_and_pinion
    joint: turn
    gear_ratio: 0.09
    rack_mass: 15.0
    cylinder: {{include: {MODULES}/cylinders/hiab033_slew_rack.yaml}}
    valve: {{include: {MODULES}/valves/ng6_12lpm.yaml}}
    control: {{force_gain: 5.4e-8, velocity_gain: 0.036}}
  - name: twist_drive
    kind: helical_rotary
    joint: twist
    gear_ratio: 0.0477
    cylinder: {{include: {MODULES}/cylinders/helical_wrist_360.yaml}}
    valve: {{include: {MODULES}/valves/ng6_40lpm.yaml}}
    control: {{force_gain: 2.0e-8, velocity_gain: 0.05}}
reference: {{kind: joint_space}}
"""
Q0 = [0.2, -0.4]
# turn: the backlash's own values (gap 2.7 mrad, the rack's inertia); twist: its own gap and mesh
GAPS = (("turn", 0.0027, 1.5e6, 170.0, 0.0), ("twist", 0.004, 8.0e5, 60.0, 0.05))


@pytest.fixture(scope="module")
def variant(tmp_path_factory):
    from vdc_compose.variant import load_variant

    path = tmp_path_factory.mktemp("turntable") / "turntable_twist.yaml"
    path.write_text(TURNTABLE)
    return load_variant(path)


@pytest.fixture(scope="module")
def plants(variant):
    from vdc_compose.sim.compiled_gear_backlash import CompiledGearBacklashPlant
    from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS, GearBacklashPlant

    options = PlantOptions(substeps=BACKLASH_SUBSTEPS, backlash_joints=GAPS)
    return (GearBacklashPlant(variant, options, deflections=[]),
            CompiledGearBacklashPlant(variant, options, deflections=[]))  # fmt: skip


def commands(t: float) -> np.ndarray:
    return np.array([0.4 * math.sin(2 * math.pi * t), 0.5 * math.sin(9 * t)])


def test_named_joints_get_their_own_gap_and_drive_inertia(variant, plants):
    python, _ = plants
    assert sorted(python.racks) == [0, 1]  # both gears, by kind: a rack and pinion and a helical actuator
    assert python.racks[0][1] == pytest.approx(15.0 * 0.09**2)  # the rack's own inertia (drive_inertia 0)
    assert python.racks[1][1] == 0.05
    assert python.gears == {0: (0.0027, 1.5e6, 170.0), 1: (0.004, 8.0e5, 60.0)}
    for delta in np.linspace(-0.00199, 0.00199, 9):  # inside the twist's 4 mrad gap, outside the turn's 2.7
        assert python.mesh_torque(delta, 3.0, 1) == 0.0
    assert python.mesh_torque(0.0021, 0.0, 1) == pytest.approx(8.0e5 * 1e-4)
    assert python.mesh_torque(0.0021, 0.0, 0) == pytest.approx(1.5e6 * (0.0021 - 0.00135))


def test_only_the_named_joints_have_a_gap(variant):
    """A gap on the helical joint alone: the rack and pinion stays an ideal gear (no body of its
    own), the state has one gear body; without joints only the rack and pinion gets one (as before)."""
    from vdc_compose.sim.gear_backlash import GearBacklashPlant

    twist = GearBacklashPlant(variant, PlantOptions(backlash_joints=GAPS[1:]))
    assert list(twist.racks) == [1] and twist.initial_state(Q0).size == 2 * 2 + 4 * 2 + 2
    default = GearBacklashPlant(variant, PlantOptions())
    assert list(default.racks) == [0] and default.gears[0] == (0.0027, 1.5e6, 170.0)


def test_python_and_compiled_gear_plants_agree(plants):
    """Derivatives at random states with both gears inside and outside their gaps, and 0.4 s
    open loop with the valves driving both gears through their gaps."""
    from test_compiled_plant import DERIVATIVE_RTOL, random_state

    python, compiled = plants
    assert compiled.gears == python.gears and compiled.racks == python.racks
    rng = np.random.default_rng(4)
    n, worst = python.n, 0.0
    for _ in range(200):
        state, command = random_state(python, rng)
        extra = []
        for k in sorted(python.racks):
            j = python.actuators[k].joint_index
            extra += [state[j] + rng.uniform(-5e-3, 5e-3), state[n + j] + rng.uniform(-0.05, 0.05)]
        state = np.concatenate([state, extra])
        expected, actual = python.derivatives(state, command), compiled.derivatives(state, command)
        scale = np.maximum(np.abs(expected), 1.0)
        worst = max(worst, float(np.max(np.abs(expected - actual) / scale)))
    assert worst <= DERIVATIVE_RTOL
    # Open loop the gears strike through their gaps, and every impact amplifies round-off: the
    # Python plant started 1e-15 rad apart from itself drifts by ~2e-8 rad in 0.4 s. The compiled
    # plant must stay within ten times that spread of the Python one.
    python.deflections.clear()
    a = b = python.initial_state(Q0)
    c = a.copy()
    c[0] += 1e-15
    for k in range(400):
        a = python.step(a, commands(k * 1e-3), 1e-3)
        b = compiled.step(b, commands(k * 1e-3), 1e-3)
    for k in range(400):
        c = python.step(c, commands(k * 1e-3), 1e-3)
    del python.deflections[400:]
    positions = np.r_[: python.n, a.size - 4, a.size - 2]  # q and theta_m of both gears
    spread = np.abs(c[positions] - a[positions]).max()
    assert 0 < spread < 1e-6
    assert np.abs(b[positions] - a[positions]).max() <= 10 * spread
    deflections = np.array(python.deflections)
    assert deflections.shape == (400, 2)
    assert np.ptp(deflections[:, 1]) > 0.004  # the twist gear crossed its gap
    assert np.abs(deflections - np.array(compiled.deflections)).max() <= 10 * spread


def _scenario(tmp_path, backlash: str):
    from vdc_compose.scenario import load_scenario

    path = tmp_path / "gaps.yaml"
    path.write_text(
        textwrap.dedent(f"""\
        name: gaps
        duration_s: 0.2
        references:
          joint_waypoints:
            points:
              - {{t: 0.0, q: {{turn: 0.2, twist: -0.4}}}}
        plant:
          model: gear_backlash
          backlash: {backlash}
        controllers: [vdc]
        metrics: [rmse_deg, backlash_true]
        """)
    )
    return load_scenario(path)


@pytest.mark.parametrize(
    ("backlash", "field", "message"),
    [
        ("{joints: {tilt: {gap: 0.003}}}", "plant.backlash.joints.tilt", "no actuator drives it"),
        ("{joints: {twist: {gap: 0.003}}}", "plant.backlash.joints.twist", "needs rack_mass > 0 or a drive_inertia"),
    ],
)
def test_a_joint_without_a_gear_or_drive_inertia_is_refused(tmp_path, variant, backlash, field, message):
    from vdc_compose.scenario.loader import ScenarioError
    from vdc_compose.sim.scenario_run import bind

    with pytest.raises(ScenarioError) as error:
        bind(_scenario(tmp_path, backlash), variant)
    assert field in str(error.value) and message in str(error.value)
    assert "gaps.yaml" in str(error.value)


def test_the_scenario_fields_reach_the_plant(tmp_path, variant):
    """backlash.joints with a value left out takes the backlash's own (stiffness, damping)."""
    from vdc_compose.sim.scenario_run import _plant_options

    scenario = _scenario(tmp_path, "{stiffness: 9.0e5, joints: {twist: {gap: 0.004, drive_inertia: 0.05}, turn: {}}}")
    options = _plant_options(scenario.runs()[0], scenario)
    assert options.backlash_joints == (("twist", 0.004, 9.0e5, 170.0, 0.05), ("turn", 0.0027, 9.0e5, 170.0, 0.0))


@pytest.mark.slow
def test_a_run_reports_every_named_gap(tmp_path, variant):
    """backlash_true.<joint> per named joint, and the gear deflection of both gears, from a
    0.05 s run of the composed controller on the turntable."""
    from vdc_compose.pipeline import compose
    from vdc_compose.sim.scenario_run import run_scenario

    scenario = _scenario(tmp_path, "{joints: {twist: {gap: 0.004, drive_inertia: 0.05}, turn: {}}}")
    scenario = scenario.model_copy(update={"duration_s": 0.05})
    source = tmp_path / "turntable_twist.yaml"
    source.write_text(TURNTABLE)
    result = run_scenario(scenario, variant, compose(source, tmp_path / "generated").target)
    m = result.metrics
    assert (m["backlash_true"], m["backlash_true.twist"], m["backlash_true.turn"]) == (0.0027, 0.004, 0.0027)
    assert sorted(result.series["gear_deflection"][1]) == ["vdc.turn_drive", "vdc.twist_drive"]
