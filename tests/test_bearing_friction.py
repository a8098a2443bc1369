"""Bearing friction of the geared joint (the slew bearing, sim/gear_backlash.py): the torque at
speed against the Stribeck formula, breakaway from rest, the Python and the compiled plant in
agreement, and the scenario's ``backlash: bearing_friction:`` block reaching the plant."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from conftest import REPO, VARIANTS  # noqa: E402

from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS, GearBacklashPlant  # noqa: E402
from vdc_compose.sim.plant import PlantOptions  # noqa: E402

BACKLASH = VARIANTS / "hiab033_backlash.yaml"
Q0 = [0.0, 0.3, -1.2]
SLEW = 0
FRICTION = dict(bearing_coulomb=100.0, bearing_stribeck_ratio=1.3, bearing_stribeck_velocity=0.01,
                bearing_viscous=40.0, bearing_smoothing=2.0e-5)  # fmt: skip
COUNT = 2 * math.pi / 16384  # one encoder count [rad]


@pytest.fixture(scope="module")
def variant():
    from vdc_compose.variant import load_variant

    return load_variant(BACKLASH)


def stribeck(v: float, coulomb=100.0, ratio=1.3, v_s=0.01, viscous=40.0, v_e=2.0e-5) -> float:
    """The model as written in the docs, independently of the plant's code."""
    return (coulomb + (ratio - 1) * coulomb * math.exp(-((v / v_s) ** 2))) * math.tanh(v / v_e) + viscous * v


def rack_in_open_gap(plant, velocity: float) -> np.ndarray:
    """At rest at Q0 but for the slew turning at ``velocity``, its rack in the middle of a wide gap."""
    state = plant.initial_state(Q0)
    state[plant.n + SLEW] = velocity
    i, _ = plant.racks[SLEW]
    state[i + 1] = velocity
    return state


@pytest.mark.parametrize("velocity", [-0.1, -0.01, -3e-5, 1e-5, 0.004, 0.02, 0.2])
def test_friction_torque_at_speed_matches_the_formula(variant, velocity):
    """Gap open (no mesh torque), no gravity about the vertical slew axis: the friction is the
    only torque the slew feels besides the velocity terms, so the difference of the joint
    accelerations with and without it is M^-1 (-T_f(v) e_slew), M from Pinocchio's CRBA."""
    import pinocchio as pin

    rough = GearBacklashPlant(variant, PlantOptions(backlash_true=0.2, **FRICTION))
    smooth = GearBacklashPlant(variant, PlantOptions(backlash_true=0.2))
    n = rough.n
    assert rough.bearing_friction(velocity) == pytest.approx(stribeck(velocity), rel=1e-12)
    state = rack_in_open_gap(rough, velocity)
    difference = (rough.derivatives(state, np.zeros(3)) - smooth.derivatives(state, np.zeros(3)))[n : 2 * n]
    q = np.zeros(rough.model.nq)
    q[rough._index] = Q0
    mass = pin.crba(rough.model, rough.data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    expected = np.linalg.solve(mass, -stribeck(velocity) * np.eye(rough.model.nv)[:, rough._index[SLEW]])
    assert difference == pytest.approx(expected[rough._index], rel=1e-9, abs=1e-12)


class _Pushed(GearBacklashPlant):
    """The geared plant with a constant torque applied to the slew (a test load)."""

    applied = 0.0

    def joint_acceleration(self, q, dq, tau):
        tau = np.array(tau, dtype=float)
        tau[SLEW] += self.applied
        return super().joint_acceleration(q, dq, tau)


@pytest.mark.parametrize("fraction", [0.5, 0.8])
def test_a_torque_below_breakaway_does_not_move_the_slew(variant, fraction):
    """From rest, a constant torque below T_s = 1.3 x 100 N m: after 1 s the slew has crept by
    less than a tenth of an encoder count (the tanh band allows v_e atanh(T / T_s) at most)."""
    plant = _Pushed(variant, PlantOptions(backlash_true=0.2, substeps=BACKLASH_SUBSTEPS, **FRICTION))
    plant.applied = fraction * 130.0
    state = rack_in_open_gap(plant, 0.0)
    for _ in range(1000):
        state = plant.step(state, np.zeros(3), 1e-3)
    assert abs(state[SLEW] - Q0[SLEW]) < 0.1 * COUNT
    assert abs(state[SLEW] - Q0[SLEW]) <= 2.0e-5 * math.atanh(fraction) * 1.0 * 1.01


def test_a_torque_above_breakaway_moves_the_slew(variant):
    """1.1 x T_s from rest breaks away and the slew follows ``J qddot = T - T_f(qdot)``, J the
    slew's inertia from Pinocchio's CRBA (the arm in its vertical plane: no coupling to lift
    and tilt), integrated here by explicit Euler at 1 us, to 1 % after 1 s."""
    import pinocchio as pin

    plant = _Pushed(variant, PlantOptions(backlash_true=0.2, substeps=BACKLASH_SUBSTEPS, **FRICTION))
    plant.applied = 1.1 * 130.0
    state = rack_in_open_gap(plant, 0.0)
    for _ in range(1000):
        state = plant.step(state, np.zeros(3), 1e-3)
    q = np.zeros(plant.model.nq)
    q[plant._index] = Q0
    inertia = pin.crba(plant.model, plant.data, q)[plant._index[SLEW], plant._index[SLEW]]
    angle = speed = 0.0
    for _ in range(1_000_000):
        speed, angle = speed + 1e-6 * (plant.applied - stribeck(speed)) / inertia, angle + 1e-6 * speed
    assert state[SLEW] - Q0[SLEW] > 5 * COUNT
    assert state[SLEW] - Q0[SLEW] == pytest.approx(angle, rel=0.01)
    assert state[plant.n + SLEW] == pytest.approx(speed, rel=0.01)


@pytest.fixture(scope="module")
def rough_plants(variant):
    from vdc_compose.sim.compiled_gear_backlash import CompiledGearBacklashPlant

    options = PlantOptions(substeps=BACKLASH_SUBSTEPS, **FRICTION)
    return GearBacklashPlant(variant, options), CompiledGearBacklashPlant(variant, options)


def test_python_and_compiled_plants_agree_with_bearing_friction(rough_plants):
    """Derivatives at slew speeds inside and outside the tanh band and the Stribeck range,
    racks in and out of mesh; then 0.5 s open loop through the gap."""
    python, compiled = rough_plants
    rng = np.random.default_rng(4)
    n = python.n
    for velocity in (0.0, 1e-5, -4e-5, 0.003, -0.01, 0.05, -0.2):
        state = python.initial_state(Q0)
        i, _ = python.racks[SLEW]
        state[n + SLEW] = velocity
        state[i] += rng.uniform(-3e-3, 3e-3)
        state[i + 1] = velocity + rng.uniform(-0.02, 0.02)
        command = rng.uniform(-0.5, 0.5, 3)
        expected, actual = python.derivatives(state, command), compiled.derivatives(state, command)
        assert actual == pytest.approx(expected, rel=1e-9, abs=1e-9 * np.abs(expected).max())
    a = b = python.initial_state(Q0)
    for k in range(500):
        command = np.array([0.3 * math.sin(6 * k * 1e-3), 0.0, 0.0])
        a, b = python.step(a, command, 1e-3), compiled.step(b, command, 1e-3)
    assert abs(a[SLEW] - Q0[SLEW]) > 10 * COUNT  # it moved
    assert np.abs(a[: 2 * n] - b[: 2 * n]).max() < 1e-8


def test_the_friction_values_are_run_time_parameters(rough_plants):
    """Another Coulomb torque is a new parameter vector of the same library (no compile)."""
    from vdc_compose.sim.compiled_gear_backlash import CompiledGearBacklashPlant

    python, compiled = rough_plants
    options = PlantOptions(substeps=BACKLASH_SUBSTEPS, **{**FRICTION, "bearing_coulomb": 300.0})
    other = CompiledGearBacklashPlant(python.variant, options)
    assert other.library_path == compiled.library_path and not other.compiled_now
    state = rack_in_open_gap(python, 0.05)
    d_100, d_300 = compiled.derivatives(state, np.zeros(3)), other.derivatives(state, np.zeros(3))
    assert d_300[python.n + SLEW] < d_100[python.n + SLEW] < 0


def test_the_scenario_block_reaches_the_plant(tmp_path):
    """``plant: backlash: bearing_friction:`` of a scenario file sets the plant's options."""
    import yaml

    from vdc_compose.scenario import load_scenario
    from vdc_compose.sim.scenario_run import _plant_options

    data = yaml.safe_load((REPO / "scenarios" / "backlash_3s.yaml").read_text())
    data["plant"]["backlash"]["bearing_friction"] = {"coulomb": 50.0, "stribeck_ratio": 1.5,
                                                     "stribeck_velocity": 0.02, "viscous": 7.0}  # fmt: skip
    path = tmp_path / "rough.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    scenario = load_scenario(path)
    options = _plant_options(scenario.runs()[0], scenario)
    assert (options.bearing_coulomb, options.bearing_stribeck_ratio) == (50.0, 1.5)
    assert (options.bearing_stribeck_velocity, options.bearing_viscous) == (0.02, 7.0)
    assert options.bearing_smoothing == 2.0e-5
