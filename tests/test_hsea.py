"""Hydraulic series elastic actuator (P-V, P-VI): spring model, plant against analytic cases,
the certificate and its mutations, the linear controller kind, and short closed loops."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml
from conftest import REPO, VARIANTS
from test_prove import failures, rewrite_output

from vdc_compose.kinds import series_elastic
from vdc_compose.pipeline import compose, derive_variant
from vdc_compose.prove import prove
from vdc_compose.sim.hsea_plant import (
    SOFT,
    STIFF,
    Contact,
    HseaPlant,
    HseaPlantOptions,
    pv_natural_frequency_hz,
    two_mass_frequencies_hz,
)
from vdc_compose.variant import load_variant

HSEA = VARIANTS / "hsea_1dof.yaml"
LINEAR = VARIANTS / "linear" / "hsea_1dof_linear.yaml"


@pytest.fixture(scope="module")
def variant():
    return load_variant(HSEA)


@pytest.fixture
def derivation():
    return derive_variant(HSEA)


# -- spring model (P-VI eqs. 33-34) ---------------------------------------------------------


def _spring(variant):
    return ca.DM(series_elastic.spring_values(variant.actuators[0].spring))


def test_spring_reproduces_the_piecewise_stiffness(variant):
    spring = variant.actuators[0].spring
    x = ca.SX.sym("x")
    force = ca.Function("f", [x], [series_elastic.spring_force(x, _spring(variant))])
    stiffness = ca.Function("k", [x], [series_elastic.spring_stiffness(x, _spring(variant))])
    plant = HseaPlant(variant)
    for value in np.linspace(-spring.range, spring.range, 61):
        if abs(abs(value) - spring.pretension) < 20 * spring.switch_width:
            continue
        assert float(force(value)) == pytest.approx(plant.spring_force(value), rel=1e-9, abs=1e-6)
        expected = spring.k_inner if abs(value) < spring.pretension else spring.k_outer
        assert float(stiffness(value)) == pytest.approx(expected, rel=1e-6)
    # 1000 N/mm inside, 500 N/mm beyond, odd, continuous at the pretension edge
    assert float(force(0.003)) == pytest.approx(3000.0, rel=1e-9)
    assert float(force(0.010)) == pytest.approx(5000.0 + 2500.0, rel=1e-9)
    assert float(force(-0.010)) == pytest.approx(-7500.0, rel=1e-9)
    edge = spring.pretension
    assert abs(float(force(edge + 1e-7)) - float(force(edge - 1e-7))) < 1.0
    assert min(float(stiffness(v)) for v in np.linspace(-0.015, 0.015, 3001)) > 0


# -- plant against analytic cases -----------------------------------------------------------


def _free_oscillation_hz(plant, state, seconds=1.0, period=1e-3):
    positions = []
    for _ in range(int(seconds / period)):
        state = plant.step(state, 0.0, period)
        positions.append(state[0])
    x = np.array(positions) - np.mean(positions)
    crossings = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    t = crossings + (-x[crossings] / (x[crossings + 1] - x[crossings]))  # interpolated, in periods
    return 1.0 / (np.mean(np.diff(t)) * period)


def test_free_oscillation_matches_the_two_mass_model(variant):
    """Valve closed, no friction or leakage: load -- spring -- piston -- oil column. The plant's
    load oscillation equals the lower mode of the analytic two-mass model (inside the pretension
    zone, k1 = 1000 N/mm)."""
    cylinder = variant.actuators[0].cylinder.model_copy(update={"leakage": 0.0, "friction": variant.actuators[0]
                                                                .cylinder.friction.model_copy(update={
                                                                    "coulomb_positive": 0.0, "coulomb_negative": 0.0,
                                                                    "viscous_positive": 0.0, "viscous_negative": 0.0})})
    actuator = variant.actuators[0].model_copy(update={"cylinder": cylinder})
    quiet = variant.model_copy(update={"actuators": (actuator,)})
    plant = HseaPlant(quiet, HseaPlantOptions(rail_coulomb=0.0, rail_viscous=0.0, valve_open=False))
    state = plant.initial_state(0.2)
    state[0] -= 0.001  # load displaced by 1 mm: 1 mm compression, inside the pretension zone
    hydraulic = plant.hydraulic_stiffness(state[2])
    expected = two_mass_frequencies_hz(plant.load_mass, plant.piston_mass, plant.k1, hydraulic)[0]
    measured = _free_oscillation_hz(plant, state)
    assert measured == pytest.approx(expected, rel=5e-3)
    # The oil column at mid-stroke is about 5x stiffer than the spring: the mode is below
    # sqrt(k1 / m_l) = 11.25 Hz, and far above P-V's 7.95 Hz (which is sqrt(k2 / m_l)).
    assert 9.0 < expected < 11.25


def test_pv_natural_frequency_is_the_outer_spring_alone(variant):
    """P-V eqs. 14-16 with Table 1: what the printed 7.95 Hz corresponds to."""
    a = variant.actuators[0]
    spring_only = math.sqrt(a.spring.k_outer / 200.0) / (2 * math.pi)
    assert spring_only == pytest.approx(7.958, abs=1e-3)  # = 7.95 Hz: K_hyd neglected, k2 = 500 N/mm
    with_oil = pv_natural_frequency_hz(a.spring.k_outer, a.cylinder.area_a, a.cylinder.stroke,
                                       a.cylinder.bulk_modulus, 200.0)  # fmt: skip
    assert with_oil == pytest.approx(7.70, abs=0.01)  # eq. 14 in series with K_hyd = 4 B A^2 / V_t
    inner = pv_natural_frequency_hz(a.spring.k_inner, a.cylinder.area_a, a.cylinder.stroke,
                                    a.cylinder.bulk_modulus, 200.0)  # fmt: skip
    assert inner == pytest.approx(10.55, abs=0.01)


def test_blocked_chamber_pressure_rise(variant):
    """Piston pushed with the valve closed and no leakage: dp_a/dt = -beta A_a v / V_a."""
    quiet = variant.model_copy(update={"actuators": (variant.actuators[0].model_copy(update={
        "cylinder": variant.actuators[0].cylinder.model_copy(update={"leakage": 0.0})}),)})  # fmt: skip
    plant = HseaPlant(quiet, HseaPlantOptions(valve_open=False))
    state = plant.initial_state(0.2)
    state[3] = 0.01  # piston velocity
    derivative = plant.derivatives(state, 0.0)
    volume_a, volume_b = plant.chamber_volumes(state[2])
    beta = quiet.actuators[0].cylinder.bulk_modulus
    assert derivative[4] == pytest.approx(-beta * plant.area_a * 0.01 / volume_a, rel=1e-12)
    assert derivative[5] == pytest.approx(beta * plant.area_b * 0.01 / volume_b, rel=1e-12)


def test_contact_is_unilateral_spring_damper():
    assert Contact().force(1.0, 1.0) == 0.0
    assert STIFF.force(STIFF.position - 1e-3, 0.1) == 0.0
    assert STIFF.force(STIFF.position + 1e-4, 0.0) == pytest.approx(STIFF.stiffness * 1e-4)
    assert SOFT.force(SOFT.position + 1e-4, -10.0) == 0.0  # never pulls


def test_rk4_substeps_converge(variant):
    """Open-loop valve excitation for 0.5 s into the stiff obstacle: 10 vs 40 substeps."""
    finals = []
    for substeps in (10, 40):
        plant = HseaPlant(variant, HseaPlantOptions(contact=Contact(0.205, STIFF.stiffness, STIFF.damping),
                                                    substeps=substeps))  # fmt: skip
        state = plant.initial_state(0.2)
        for k in range(500):
            state = plant.step(state, 0.05 * math.sin(2 * math.pi * 2 * k * 1e-3) + 0.02, 1e-3)
        finals.append(state)
    assert abs(finals[0][0] - finals[1][0]) < 1e-7  # m
    assert abs(finals[0][4] - finals[1][4]) < 1e-3 * abs(finals[1][4])


# -- the certificate ------------------------------------------------------------------------


def test_hsea_is_checked_with_the_contact_assumption(derivation):
    certificate = prove(derivation)
    assert not certificate.refuted, certificate.failures
    # one identity is approximate by design (smooth vs piecewise-linear spring): floating-point only
    assert certificate.status == "CHECKED"
    (approximate,) = certificate.float_tests
    assert "f_s of P-VI eq. 33 away from the switches" in approximate.name
    assert "tanh saturation" in approximate.reason
    assert any("smooth spring model" in r.name and r.decision == "branches" for r in certificate.identities)
    assert {c.cut.name for c in certificate.cuts} == {"vcp_load", "vcp_load_environment", "port_load"}
    assert any("Contact with a passive environment" in a for a in certificate.assumptions)
    assert certificate.seconds < 10


def test_refutes_spring_force_with_flipped_sign_in_the_transmission(derivation):
    # the spring pushes the piston forward instead of holding it back: f_cr = -f_sr + F*_r
    derivation = rewrite_output(derivation, "hsea", "control", "f_pr", lambda o, s: o["f_pr"] - 2 * s["tau_r"])
    text = failures(prove(derivation))
    assert "hsea: piston force pass" in text
    assert "spring required velocity" not in text


def test_refutes_spring_law_with_flipped_force_error(derivation):
    derivation = rewrite_output(derivation, "hsea", "control", "dx_r",
                   lambda o, s: 2 * s["dq_r"] - o["dx_r"])  # fmt: skip
    assert "hsea: spring required velocity" in failures(prove(derivation))


def test_refutes_environment_force_without_the_declared_assumption():
    """Declared free space, but the environment cut feeds a force into the load's force pass."""
    variant = load_variant(HSEA)
    free = variant.model_copy(update={"actuators": (variant.actuators[0].model_copy(
        update={"environment": "free_space"}),)})  # fmt: skip
    from vdc_compose.derive import derive
    from vdc_compose.sog import build_sog

    derivation = derive(build_sog(free))
    assert not prove(derivation).refuted
    derivation = rewrite_output(derivation, "load_environment", "backward", "F_r",
                   lambda o, s: ca.vertcat(1000.0, ca.DM.zeros(5)))  # fmt: skip
    text = failures(prove(derivation))
    assert "load_environment: environment cut G_load declared free space" in text


def test_refutes_negative_spring_gain(derivation):
    from test_prove import set_default

    derivation = set_default(derivation, "hsea", "spring_gain", (-30.0,))
    assert "hsea: lambda_s > 0" in failures(prove(derivation))


# -- the linear controller kind: no certificate, said so ---------------------------------


def test_linear_kind_has_no_certificate_and_says_so(tmp_path):
    derivation = derive_variant(LINEAR)
    certificate = prove(derivation)
    assert not certificate.proven and "no stability certificate (linear P-V design)" in certificate.uncertified
    result = compose(LINEAR, tmp_path)
    text = (result.target / "proof.md").read_text()
    assert "NONE" in text and "no stability certificate (linear P-V design)" in text
    assert "PROVEN" not in text
    cli = subprocess.run([sys.executable, "-m", "vdc_compose", "prove", str(LINEAR)], cwd=REPO,
                         capture_output=True, text=True)  # fmt: skip
    assert cli.returncode == 1 and "NOT CERTIFIED" in cli.stdout


def test_committed_linear_folder_is_current(tmp_path):
    fresh = compose(LINEAR, tmp_path).target
    committed = REPO / "generated" / "hsea_1dof_linear"
    names = sorted(p.relative_to(fresh).as_posix() for p in fresh.rglob("*") if p.is_file())
    assert names == sorted(p.relative_to(committed).as_posix() for p in committed.rglob("*") if p.is_file())
    for name in names:
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), name


def test_linear_law_against_numpy(tmp_path):
    """u of P-V eq. 13 (stabilising signs) and one step of the PBIC admittance (eqs. 20-23)."""
    from vdc_compose import Controller

    variant = load_variant(LINEAR)
    spec, a = variant.actuators[0].linear, variant.actuators[0]
    controller = Controller(compose(LINEAR, tmp_path).target)
    assert controller.reset() == 0
    x_l, x_sp, p_a, p_b, x_r = 0.2, 0.002, 6.0e6, 8.0e6, 0.205
    out = controller.step({"q.load": x_l, "dq.load": 0.01, "x_sp.hsea": x_sp, "dx_sp.hsea": 0.0, "p_a.hsea": p_a,
                           "p_b.hsea": p_b, "p_s": 2e7, "p_t": 0.0},
                          {"q_d.load": x_r, "dq_d.load": 0.0, "ddq_d.load": 0.0})  # fmt: skip
    f_e = a.spring.k_inner * x_sp
    omega = 2 * math.pi * spec.contact_frequency_hz
    m_d = spec.contact_stiffness / omega**2
    dx_e = 1e-3 * f_e / m_d
    x_e = 1e-3 * dx_e
    x_ref = x_r - x_e
    p_l = p_a - a.cylinder.area_b / a.cylinder.area_a * p_b
    u = (spec.position_gain_load * (x_ref - x_l) + spec.position_gain_cylinder * (x_ref - x_l - x_sp)
         - spec.velocity_gain_load * 0.01 - spec.velocity_gain_cylinder * 0.01 - spec.pressure_gain * p_l)  # fmt: skip
    assert out["x_ref.hsea"] == pytest.approx(x_ref, rel=1e-12)
    assert out["u.hsea"] == pytest.approx(max(min(u, 1.0), -1.0), rel=1e-9, abs=1e-12)
    assert out["f_e.load"] == pytest.approx(f_e, rel=1e-6)


# -- the impedance law (P-VI eq. 37) ---------------------------------------------------------


def test_impedance_required_velocity_and_its_derivative(derivation, variant):
    kernel = next(k.function for k in derivation.subsystem("references").kernels
                  if k.function.name().endswith("_impedance"))  # fmt: skip
    spring = _spring(variant)
    d_x, d_d = variant.actuators[0].impedance.stiffness_gain, variant.actuators[0].impedance.force_gain
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, dq, q_d, dq_d, ddq_d = rng.uniform(0.1, 0.3), *rng.uniform(-0.05, 0.05, 2), 0.2, rng.uniform(-1, 1)
        x_sp, dx_sp = rng.uniform(-0.012, 0.012), rng.uniform(-0.02, 0.02)
        args = dict(q=q, dq=dq, q_d=q_d, dq_d=dq_d, ddq_d=ddq_d, x_sp=x_sp, dx_sp=dx_sp, impedance=d_d,
                    desired_force=0.0, spring=spring, **{"lambda": d_x})  # fmt: skip
        out = kernel(**args)
        f_e = float(out["f_e"])
        assert float(out["dq_r"]) == pytest.approx(dq_d + d_x * (q_d - q) - d_d * f_e, rel=1e-12)
        h = 1e-7  # finite difference along the motion: q, q_d, dq_d, x_sp advance with their rates
        ahead = kernel(**{**args, "q": q + h * dq, "q_d": q_d + h * dq_d, "dq_d": dq_d + h * ddq_d,
                          "x_sp": x_sp + h * dx_sp})  # fmt: skip
        numeric = (float(ahead["dq_r"]) - float(out["dq_r"])) / h
        assert float(out["ddq_r"]) == pytest.approx(numeric, rel=1e-4, abs=1e-6)


# -- short closed loops ---------------------------------------------------------------------


def test_short_free_space_move_tracks(tmp_path, variant):
    """Impedance controller, 2.5 s of the outward move in free space (no contact yet), through
    the one closed loop with the rig's spring-compression sensor."""
    from vdc_compose import Controller
    from vdc_compose.sim.closed_loop import VdcLoopController, run
    from vdc_compose.sim.sensors import SensorOptions
    from vdc_compose.sim.series_elastic_rig import SeriesElasticRig
    from vdc_compose.sim.trajectories import PointToPoint

    controller = Controller(compose(HSEA, tmp_path).target)
    assert controller.reset() == 0
    rig = SeriesElasticRig(HseaPlant(variant, HseaPlantOptions(contact=STIFF)))
    loop = VdcLoopController(controller, ["load"], ["hsea"], rig.supply, rig.tank, extra_sensors=rig.extra_sensors)
    reference = PointToPoint.through([[0.10], [0.32]], [(0.5, 4.5)])
    trace = run(rig, loop, reference, 2.5, [0.10], SensorOptions(prismatic_resolution=1e-6), seed=1,
                probes={"wall": rig.wall_force}, outputs=("f_e.load",))  # fmt: skip
    error = (trace.q_d - trace.q)[:, 0]
    assert np.all(trace.signals["wall"] == 0) and np.all(trace.status == 0)
    assert np.abs(error).max() < 0.015  # m; see README: the static position stiffness K_O D_x is low
    assert trace.q[-1, 0] > 0.2
    assert np.abs(trace.signals["f_e.load"]).max() < 200.0  # N: free space, only the load's inertia


@pytest.fixture(scope="module")
def scenario_results():
    from vdc_compose.pipeline import simulate

    return {name: simulate(HSEA, name).result for name in ("hsea_stiff_contact", "hsea_soft_contact")}


CONTACT = ["hsea_stiff_contact", "hsea_soft_contact"]


@pytest.mark.slow
@pytest.mark.parametrize("name", CONTACT)
def test_impedance_lowers_the_spring_measured_contact_force(scenario_results, name):
    """P-VI Fig. 8: with the impedance law the contact force the spring measures (eq. 33) is lower
    than under position control (D_d = 0), at its peak and held; the estimate is the obstacle's
    force; the obstacle's own impact peak is reported apart (above the spring's at the steel stop)."""
    m = scenario_results[name].metrics
    assert m["peak_contact_force_n.impedance"] < 0.6 * m["peak_contact_force_n.baseline"]
    assert m["hold_contact_force_n.impedance"] < 0.5 * m["hold_contact_force_n.baseline"]
    for run in ("impedance", "baseline", "linear"):
        assert abs(m[f"hold_contact_force_n.{run}"] - m[f"hold_obstacle_force_n.{run}"]) < 5.0  # N
        if name == "hsea_stiff_contact":  # the load's momentum meets 20 000 N/mm before the spring sees it
            assert m[f"impact_force_n.{run}"] > 1.5 * m[f"peak_contact_force_n.{run}"]
        assert 0.5 < m[f"static_error_mm.{run}"] < 2.0  # mm: held 2 mm short of the reference (P-VI: 1.5 mm)
    assert all(scenario_results[name].acceptance.values()), scenario_results[name].acceptance


@pytest.mark.slow
@pytest.mark.parametrize("name", [
    pytest.param("hsea_stiff_contact", marks=pytest.mark.xfail(strict=True, reason=(
        "spring-measured peak with impedance is 0.52x the position control's (450 / 870 N), not <= 0.5x: "
        "the impact of the 200 kg load compresses the spring before the force term acts (docs/results.md)"))),
    "hsea_soft_contact",  # 0.49x (207 / 420 N)
])  # fmt: skip
def test_impedance_halves_the_peak_contact_force_as_p_vi(scenario_results, name):
    """P-VI: the impedance controller "significantly decreases" the contact force; the half is our reading."""
    m = scenario_results[name].metrics
    assert m["peak_contact_force_n.impedance"] <= 0.5 * m["peak_contact_force_n.baseline"]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "free-space error with impedance 4.9 mm out / 4.5 mm back, not P-VI's 1.4 / 1.8 mm: the 24 Hz rate "
    "filters, the 30 Hz spool, the unmodelled rail friction and the force term each add 1-2 mm through the "
    "slow position gain D_x = 1.75 1/s (table in docs/results.md)"))  # fmt: skip
def test_free_space_error_as_p_vi(scenario_results):
    """P-VI: load position error without contact about 1.4 mm (positive) and 1.8 mm (negative)."""
    m = scenario_results["hsea_stiff_contact"].metrics
    assert abs(m["free_space_error_mm.impedance.positive"] - 1.4) <= 0.3
    assert abs(m["free_space_error_mm.impedance.negative"] - 1.8) <= 0.3


def test_scenarios_are_shipped_files():
    from vdc_compose.scenario import load_scenario, shipped_scenarios

    for name in ("hsea_stiff_contact", "hsea_soft_contact"):
        scenario = load_scenario(shipped_scenarios()[name])
        assert scenario.plant.model == "hsea" and scenario.plant.wall.position == 0.30
        assert [run.name for run in scenario.runs()] == ["impedance", "baseline", "linear"]


MODULES = VARIANTS / "modules"
# hsea_1dof with names no shipped file uses: the load is a carriage, the actuator a ram
PRESS_RIG = f"""
name: press_rig_t1
description: a test rig whose load is a carriage driven by a ram
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: 20.0e6, tank_pressure: 0.0}}
control: {{rate_hz: 1000.0, force_derivative_filter_hz: 8.0}}
links:
  - include: {MODULES}/links/hsea_load.yaml
    name: carriage
    joint: {{name: carriage}}
actuators:
  - include: {MODULES}/actuators/hsea_series_elastic.yaml
    name: ram
    joint: carriage
controller: vdc
"""


def short_contact_scenario(folder, name: str):
    """A shipped contact scenario (wall, controllers, metrics, acceptance) with its joint renamed,
    cut short as the file runs it: a 2 s quintic 0.10 -> 0.15 m ending 2 mm past the wall at
    0.148 m, held to 3 s (0.5 s measured), back to 0.10 m by 5 s, 5.5 s in all."""
    data = yaml.safe_load((REPO / "scenarios" / f"{name}.yaml").read_text().replace("load", "carriage"))
    data.update(name=f"{name}_short", duration_s=5.5)
    data["references"]["joint_waypoints"]["points"] = [
        {"t": 0.0, "q": {"carriage": 0.10}}, {"t": 0.1}, {"t": 2.1, "q": {"carriage": 0.15}}, {"t": 3.0},
        {"t": 5.0, "q": {"carriage": 0.10}}]  # fmt: skip
    data["plant"]["wall"]["position"] = 0.148
    for metric in data["metrics"]:
        metric.update({"window": [2.5, 3.0]} if "window" in metric else {})
        metric.update({"windows": [[2.5, 3.0]]} if "windows" in metric else {})
    path = folder / f"{name}_short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("name", CONTACT)
def test_contact_scenario_runs_on_a_rig_written_here(tmp_path, name):
    """A contact file binds to other joint and actuator names; the linear baseline is composed
    from the rig on the fly; every metric and the file's acceptance are evaluated; the short cut
    shows P-VI's effect: the spring-measured force lower with impedance, peak and held."""
    from vdc_compose.pipeline import simulate

    (tmp_path / "press_rig_t1.yaml").write_text(PRESS_RIG)
    result = simulate(tmp_path / "press_rig_t1.yaml", short_contact_scenario(tmp_path, name)).result
    m = result.metrics
    assert result.variant == "press_rig_t1" and list(result.runs) == ["impedance", "baseline", "linear"]
    assert len(result.acceptance) == 4 and all(result.acceptance.values()), result.acceptance
    for run in ("impedance", "baseline", "linear"):
        assert m[f"peak_contact_force_n.{run}"] > 100.0  # every run meets the wall
        assert m[f"hold_contact_force_n.{run}"] > 10.0  # and is held against it
        assert abs(m[f"hold_contact_force_n.{run}"] - m[f"hold_obstacle_force_n.{run}"]) < 5.0
        assert m[f"impact_force_n.{run}"] > 0.0
        assert m[f"free_space_error_mm.{run}.negative"] < 20.0  # the return is measured
    peaks = m["peak_contact_force_n.impedance"], m["peak_contact_force_n.baseline"]
    assert m["ratio.impedance_over_baseline"] == peaks[0] / peaks[1]
    # the P-V law's PBIC only shifts its reference by x_e: it holds the most force
    assert m["hold_contact_force_n.linear"] > m["hold_contact_force_n.baseline"]
    assert {"contact_force", "spring_compression"} <= set(result.series)


def test_generated_folder_is_listed(variant):
    proof = (REPO / "generated" / variant.name / "proof.md").read_text()
    assert proof.startswith("# Stability certificate of hsea_1dof: CHECKED")
    assert Path(LINEAR).is_file()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hsea_stiff_contact", "hsea_soft_contact"])
def test_hsea_scenarios_match_golden(tmp_path, name):
    """Regression: re-simulate through the CLI with --check against tests/golden/<name>."""
    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "simulate", str(HSEA), "--scenario", name, "-o", str(tmp_path / "out"),
         "--check"],
        cwd=REPO, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "matches" in result.stdout
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["accepted"] is True
    for figure in ("summary.json", "trace.csv", "contact_force.png", "error_load.png"):
        assert (tmp_path / "out" / figure).is_file()


def _p6_benchmark():
    """benchmarks/p6_hsea.py as a module."""
    import importlib.util

    if "p6_hsea" not in sys.modules:
        spec = importlib.util.spec_from_file_location("p6_hsea", REPO / "benchmarks" / "p6_hsea.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules["p6_hsea"] = module
        spec.loader.exec_module(module)
    return sys.modules["p6_hsea"]


def test_position_control_mode_grows_where_impedance_damps_it():
    """docs/results.md: without the rail's friction, the D_d = 0 baseline's 11 Hz load-spring
    mode grows from a 0.1 mm step at rest; P-VI's D_d = 5e-5 damps it (about 5 s)."""
    bench = _p6_benchmark()
    step = ([[bench.START], [bench.START + 1e-4]], [(0.5, 0.6)])
    swings = {}
    for name, d_d in (("impedance", 5e-5), ("position", 0.0)):
        params = {"references.impedance_load": d_d}
        trace, _ = bench.run(params=params, options=bench.NO_RAIL, points=step, duration=3.0)
        force, t = trace.signals["f_e.load"], trace.time
        swings[name] = [np.ptp(force[(t >= a) & (t < a + 0.5)]) for a in (1.0, 2.5)]
    assert swings["impedance"][1] < 50.0  # N peak to peak: quiet
    assert swings["position"][1] > 2 * swings["position"][0] > 1000.0  # N: growing


@pytest.mark.slow
def test_free_space_error_comes_from_the_terms_listed():
    """docs/results.md: the five terms removed, the free-space error falls from about 4.9 mm to
    a quarter of a millimetre; the rate filters alone give about 2 mm of it."""
    bench = _p6_benchmark()
    terms = bench._terms()
    shipped = bench.free_space_mm()
    none = bench.free_space_mm(**bench._merged(list(terms.values())))
    sensors_only = bench.free_space_mm(**bench._merged([v for k, v in terms.items() if not k.startswith("24 Hz")]))
    assert min(shipped) > 4.0 and max(none) < 0.5
    assert 1.5 < min(sensors_only) and max(sensors_only) < 2.5
