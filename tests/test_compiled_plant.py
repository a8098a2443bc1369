"""The compiled plants against the Python plants and Pinocchio: derivatives at random states,
rigid-body accelerations against ABA, one period and 1 s open loop against ArmPlant.step,
refusals, a short closed loop with both plants, and the same for the arm on a moving platform.

Tolerances, and why:
- derivatives: relative error <= 1e-9 per block (q rates, joint accelerations, and each
  hydraulic rate), relative to that block's largest magnitude at the state. Both sides
  evaluate the same equations in double precision; they differ only in operation order
  (ABA vs RNEA + Cholesky, CasADi's common-subexpression rewriting), which costs about
  1e-15 times the mass matrix's condition number (measured worst 3e-14 on the grapple).
  1e-9 keeps five decades of margin and is still far below any modelling term: dropping
  the leakage, the viscous friction or one passive-joint damping changes a rate by more
  than 1e-6 relative.
- one period / 1 s open loop: 1e-10 rad (m) on positions, 1e-8 rad/s on velocities,
  1e-9 relative on pressures (measured 4e-15 rad, 3e-14 rad/s, 2e-14 after 1 s).
- closed loop 1.5 s: 1e-9 rad on the trajectory (measured 2e-16: the rounding differences
  stay below one encoder count, so the controller sees identical sensors).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from conftest import VARIANTS  # noqa: E402

from vdc_compose.sim.compiled_plant import (  # noqa: E402
    CompiledArmPlant,
    PlantBuildError,
    make_arm_plant,
    transmission,
)
from vdc_compose.sim.plant import ArmPlant, PlantOptions  # noqa: E402

Q0 = [0.0, 0.3, -1.2]
DERIVATIVE_RTOL = 1e-9
NAMES = ("hiab033_arm", "hiab033_telescope", "hiab033_grapple")


@pytest.fixture(scope="module", params=NAMES)
def plants(request):
    from vdc_compose.variant import load_variant

    variant = load_variant(VARIANTS / f"{request.param}.yaml")
    return ArmPlant(variant), CompiledArmPlant(variant)


@pytest.fixture(scope="module")
def arm_plants(arm_variant):
    return ArmPlant(arm_variant), CompiledArmPlant(arm_variant)


def random_state(plant: ArmPlant, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Positions inside the joint limits, velocities, pressures between tank and supply,
    spools on both sides of their saturation at +-1, spool rates, commands beyond +-1."""
    links = plant.variant.links
    q = rng.uniform([link.joint.limits.lower for link in links], [link.joint.limits.upper for link in links])
    dq = rng.uniform(-0.5, 0.5, plant.n)
    hydraulics = []
    for _ in plant.actuators:
        hydraulics += [rng.uniform(plant.tank, plant.supply), rng.uniform(plant.tank, plant.supply),
                       rng.uniform(-1.2, 1.2), rng.uniform(-50.0, 50.0)]  # fmt: skip
    return np.concatenate([q, dq, hydraulics]), rng.uniform(-1.5, 1.5, len(plant.actuators))


def blocks(plant: ArmPlant) -> list[slice]:
    n = plant.n
    return [slice(0, n), slice(n, 2 * n)] + [slice(i, i + 1) for i in range(2 * n, 2 * n + 4 * len(plant.actuators))]


def relative_block_error(expected: np.ndarray, actual: np.ndarray, plant: ArmPlant) -> float:
    worst = 0.0
    for block in blocks(plant):
        scale = np.abs(expected[block]).max()
        error = np.abs(expected[block] - actual[block]).max()
        worst = max(worst, error / scale if scale > 0 else error)
    return worst


def test_derivatives_match_python_plant_at_random_states(plants):
    python, compiled = plants
    rng = np.random.default_rng(5)
    worst = 0.0
    held = 0
    for _ in range(200):
        state, command = random_state(python, rng)
        expected = python.derivatives(state, command)
        worst = max(worst, relative_block_error(expected, compiled.derivatives(state, command), python))
        held += sum(expected[2 * python.n + 4 * k + 3] == 0.0 for k in range(len(python.actuators)))
    assert worst <= DERIVATIVE_RTOL
    assert held > 0  # the spool saturation branch was exercised


def test_a_dropped_term_is_caught(arm_plants):
    """The check can fail: the compiled plant without leakage differs beyond the tolerance."""
    python, _ = arm_plants
    leaky = ArmPlant(python.variant)
    for a in leaky.actuators:
        a.leakage = 0.0
    rng = np.random.default_rng(6)
    state, command = random_state(python, rng)
    assert relative_block_error(leaky.derivatives(state, command), python.derivatives(state, command),
                                python) > 1e3 * DERIVATIVE_RTOL  # fmt: skip


def test_rigid_body_accelerations_match_pinocchio_aba(plants):
    """Valves closed, chambers at equal pressure, no friction terms left but the
    rigid body: compare the compiled forward dynamics with Pinocchio's ABA directly."""
    import casadi as ca
    import pinocchio as pin

    from vdc_compose.sim.forward_dynamics import TreeDynamics

    python, _ = plants
    model, data = python.model, python.model.createData()
    n = model.nv
    q, dq, tau = (ca.SX.sym(s, n) for s in ("q", "dq", "tau"))
    forward = ca.Function("fd", [q, dq, tau], [TreeDynamics(model).forward_dynamics(q, dq, tau)])
    rng = np.random.default_rng(7)
    for _ in range(50):
        qq, vv, tt = rng.uniform(-1.5, 1.5, n), rng.uniform(-1, 1, n), rng.uniform(-2e4, 2e4, n)
        expected = pin.aba(model, data, qq, vv, tt)
        actual = np.array(forward(qq, vv, tt)).ravel()
        assert np.abs(actual - expected).max() <= 1e-10 * np.abs(expected).max()


def sine_commands(t: float) -> np.ndarray:
    return np.array([0.3 * math.sin(2 * math.pi * t), 0.2 * math.sin(3 * t), -0.2 * math.sin(5 * t)])


def assert_states_close(expected: np.ndarray, actual: np.ndarray, n: int):
    assert np.abs(actual[:n] - expected[:n]).max() <= 1e-10
    assert np.abs(actual[n : 2 * n] - expected[n : 2 * n]).max() <= 1e-8
    pressures = np.r_[2 * n : len(expected)].reshape(-1, 4)[:, :2].ravel()
    assert np.abs((actual[pressures] - expected[pressures]) / expected[pressures]).max() <= 1e-9


def test_one_period_and_one_second_open_loop_match_python_step(arm_plants):
    python, compiled = arm_plants
    state = python.initial_state(Q0)
    assert_states_close(python.step(state, sine_commands(0.1), 1e-3), compiled.step(state, sine_commands(0.1), 1e-3),
                        python.n)  # fmt: skip
    a = b = python.initial_state(Q0)
    for k in range(1000):
        a = python.step(a, sine_commands(k * 1e-3), 1e-3)
        b = compiled.step(b, sine_commands(k * 1e-3), 1e-3)
    assert_states_close(a, b, python.n)
    assert np.abs(a[:3] - Q0).max() > 1e-3  # the arm moved


def test_step_advances_time_and_leaves_its_input_alone(arm_plants):
    _, compiled = arm_plants
    state = compiled.initial_state(Q0)
    before, t0 = state.copy(), compiled.time
    compiled.step(state, np.zeros(3), 1e-3)
    assert np.array_equal(state, before) and compiled.time == pytest.approx(t0 + 1e-3)


def test_wrong_sizes_are_refused(arm_plants):
    _, compiled = arm_plants
    state = compiled.initial_state(Q0)
    with pytest.raises(ValueError, match=r"state has shape \(17,\), expected \(18,\)"):
        compiled.step(state[:-1], np.zeros(3), 1e-3)
    with pytest.raises(ValueError, match="one valve command per actuator"):
        compiled.derivatives(state, np.zeros(4))


def test_unknown_actuator_kind_is_refused_without_fallback(arm_variant, monkeypatch):
    import vdc_compose.sim.compiled_plant as compiled_plant

    class Helical:
        name, kind = "wrist_rotator", "helical"

    with pytest.raises(PlantBuildError, match="kind 'helical'.*--plant python"):
        transmission(Helical())
    monkeypatch.setattr(compiled_plant, "transmission", lambda actuator, tape=None: transmission(Helical()))
    with pytest.raises(PlantBuildError, match="--plant python"):
        make_arm_plant(arm_variant, PlantOptions(), "compiled")
    with pytest.raises(PlantBuildError, match="--plant python"):
        make_arm_plant(arm_variant, PlantOptions(), "auto")
    assert type(make_arm_plant(arm_variant, PlantOptions(), "python")) is ArmPlant
    with pytest.raises(ValueError, match="auto, compiled, python"):
        make_arm_plant(arm_variant, PlantOptions(), "fortran")


def test_a_failing_compiler_is_an_error_naming_the_python_plant(arm_variant, monkeypatch, tmp_path):
    """No silent fallback: a topology that must be compiled with a broken compiler raises."""
    monkeypatch.setenv("VDC_COMPOSE_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "false")
    with pytest.raises(PlantBuildError, match="--plant python"):
        make_arm_plant(arm_variant, PlantOptions(substeps=7), "compiled")


def test_options_are_run_time_parameters(arm_variant):
    """Mismatch factors are parameters: the same library, a different parameter vector, and
    the step of the Python plant with the same options."""
    nominal = CompiledArmPlant(arm_variant)
    heavy = CompiledArmPlant(arm_variant, PlantOptions(mass_scale=1.1, valve_scale=1.05))
    assert heavy.library_path == nominal.library_path and heavy.topology_key == nominal.topology_key
    assert not np.array_equal(heavy.parameters, nominal.parameters)
    python = ArmPlant(arm_variant, PlantOptions(mass_scale=1.1, valve_scale=1.05))
    state = python.initial_state(Q0)
    assert_states_close(python.step(state, sine_commands(0.2), 1e-3), heavy.step(state, sine_commands(0.2), 1e-3), 3)
    assert np.abs(nominal.step(state, sine_commands(0.2), 1e-3) - heavy.step(state, sine_commands(0.2), 1e-3)).max() > 1


def test_short_arm_tracking_run_is_the_same_with_both_plants(arm_variant, arm_generated):
    from vdc_compose.sim.closed_loop import run
    from vdc_compose.sim.closed_loop import vdc_loop as _vdc
    from vdc_compose.sim.trajectories import PointToPoint

    q0, q1 = np.array(Q0), np.array([0.4, 0.7, -0.7])
    reference = PointToPoint.through([q0, q1, q0], [(1.0, 4.0), (5.0, 8.0)])
    traces = [run(plant, _vdc(arm_generated, arm_variant, adapt=False), reference, 1.5, q0, seed=1)
              for plant in (ArmPlant(arm_variant), CompiledArmPlant(arm_variant))]  # fmt: skip
    assert np.abs(traces[0].q - traces[1].q).max() <= 1e-9
    assert np.abs(traces[0].u - traces[1].u).max() <= 1e-9
    assert np.abs(traces[0].q[-1] - q0).max() > 1e-3  # the reference moved the arm


@pytest.fixture(scope="module")
def platform_plants():
    from vdc_compose.sim.compiled_platform import CompiledPlatformArmPlant
    from vdc_compose.sim.platform import PlatformArmPlant
    from vdc_compose.variant import load_variant

    variant = load_variant(VARIANTS / "hiab033_floating.yaml")
    return PlatformArmPlant(variant), CompiledPlatformArmPlant(variant)


def test_platform_derivatives_match_at_random_states_and_times(platform_plants):
    """The prescribed base motion (same sinusoids and central differences, in C) enters the
    arm as in PlatformArmPlant's M_aa qddot_a = tau_a - h_a - M_ab a_base."""
    python, compiled = platform_plants
    rng = np.random.default_rng(8)
    worst = 0.0
    for _ in range(100):
        state, command = random_state(python, rng)
        python.time = compiled.time = rng.uniform(0.0, 10.0)
        expected = python.derivatives(state, command)
        worst = max(worst, relative_block_error(expected, compiled.derivatives(state, command), python))
    assert worst <= DERIVATIVE_RTOL


def test_platform_periods_match_python_steps(platform_plants):
    python, compiled = platform_plants
    python.time = compiled.time = 0.25
    a = b = python.initial_state(Q0)
    for k in range(100):
        a = python.step(a, sine_commands(k * 1e-3), 1e-3)
        b = compiled.step(b, sine_commands(k * 1e-3), 1e-3)
    assert_states_close(a, b, python.n)
    assert compiled.time == python.time


def test_platform_base_twist_matches(platform_plants):
    """The IMU signals the scenario reads from the plant come from the C as well."""
    python, compiled = platform_plants
    for t in (0.0, 0.1234, 3.3, 9.999):
        (v_py, a_py), (v_c, a_c) = python.base_twist(t), compiled.base_twist(t)
        assert np.abs(v_c - v_py).max() <= 1e-12 and np.abs(a_c - a_py).max() <= 1e-9 * np.abs(a_py).max()


def test_bench_prints_both_plants(capsys):
    from vdc_compose.sim.compiled_plant import main

    assert main(["--bench", str(VARIANTS / "hiab033_arm.yaml"), "--seconds", "0.05"]) == 0
    out = capsys.readouterr().out
    assert "python   plant:" in out and "compiled plant:" in out and "simulated s per wall s" in out


def test_simulate_refuses_an_unknown_plant_kind(tmp_path):
    import subprocess
    import sys

    from conftest import FLAGSHIP, REPO

    result = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(FLAGSHIP), "--scenario",
                             "arm_tracking", "-o", str(tmp_path / "out"), "--plant", "fortran"],
                            cwd=REPO, capture_output=True, text=True, timeout=120)  # fmt: skip
    flat = " ".join(result.stderr.replace("│", " ").split())  # the message may be drawn in a wrapped box
    assert result.returncode == 2 and "'fortran' is not one of 'auto', 'compiled', 'python'" in flat
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def gear_plants():
    from vdc_compose.sim.compiled_gear_backlash import CompiledGearBacklashPlant
    from vdc_compose.sim.gear_backlash import GearBacklashPlant
    from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS
    from vdc_compose.variant import load_variant

    variant = load_variant(VARIANTS / "hiab033_backlash.yaml")
    options = PlantOptions(substeps=BACKLASH_SUBSTEPS)
    return GearBacklashPlant(variant, options, deflections=[]), CompiledGearBacklashPlant(variant, options,
                                                                                          deflections=[])  # fmt: skip


def test_gear_backlash_derivatives_match_at_random_states(gear_plants):
    """Racks inside and outside their gap (deflections up to +-3 mrad, gap 2.7 mrad)."""
    python, compiled = gear_plants
    rng = np.random.default_rng(9)
    worst = 0.0
    n = python.n
    for _ in range(200):
        state, command = random_state(python, rng)
        racks = []
        for k in python.racks:
            j = python.actuators[k].joint_index
            racks += [state[j] + rng.uniform(-3e-3, 3e-3), state[n + j] + rng.uniform(-0.05, 0.05)]
        state = np.concatenate([state, racks])
        expected = python.derivatives(state, command)
        actual = compiled.derivatives(state, command)
        rack_blocks = [slice(i, i + 1) for i in range(2 * n + 4 * len(python.actuators), state.size)]
        worst = max(worst, relative_block_error(expected, actual, python))
        for block in rack_blocks:
            scale = np.abs(expected[block]).max()
            worst = max(worst, np.abs(expected[block] - actual[block]).max() / (scale or 1.0))
    assert worst <= DERIVATIVE_RTOL


def test_gear_backlash_open_loop_matches_and_records_deflections(gear_plants):
    python, compiled = gear_plants
    a = b = python.initial_state(Q0)
    for k in range(300):
        a = python.step(a, sine_commands(k * 1e-3), 1e-3)
        b = compiled.step(b, sine_commands(k * 1e-3), 1e-3)
    assert_states_close(a[:-2], b[:-2], python.n)
    assert np.abs(a[-2:] - b[-2:]).max() <= 1e-8
    assert np.allclose(python.deflections, compiled.deflections, rtol=0, atol=1e-10)


def test_auto_compiles_every_plant_model(arm_variant):
    from vdc_compose.sim.compiled_gear_backlash import CompiledGearBacklashPlant
    from vdc_compose.sim.compiled_hsea import CompiledHseaPlant
    from vdc_compose.sim.hsea_plant import HseaPlant
    from vdc_compose.variant import load_variant

    assert isinstance(make_arm_plant(arm_variant, PlantOptions(), "auto"), CompiledArmPlant)
    geared = make_arm_plant(load_variant(VARIANTS / "hiab033_backlash.yaml"), PlantOptions(), "auto", "gear_backlash")
    assert type(geared) is CompiledGearBacklashPlant
    hsea = load_variant(VARIANTS / "hsea_1dof.yaml")
    assert type(make_arm_plant(hsea, None, "auto", "hsea")) is CompiledHseaPlant
    assert type(make_arm_plant(hsea, None, "python", "hsea")) is HseaPlant
