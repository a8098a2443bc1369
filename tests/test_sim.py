"""The simulator: plant checks against analytic cases, convergence, determinism, and the
regression of the arm_tracking scenario against its golden traces."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from conftest import FLAGSHIP, REPO  # noqa: E402

from vdc_compose.sim.closed_loop import ProportionalController, run  # noqa: E402
from vdc_compose.sim.plant import ArmPlant, PlantOptions  # noqa: E402
from vdc_compose.sim.sensors import SecondOrderLowPass, SensorModel, SensorOptions  # noqa: E402
from vdc_compose.sim.trajectories import PointToPoint  # noqa: E402

Q0 = [0.0, 0.3, -1.2]


@pytest.fixture(scope="module")
def plant(arm_variant):
    return ArmPlant(arm_variant)


def sine_commands(t):
    return np.array([0.3 * math.sin(2 * math.pi * t), 0.2 * math.sin(3 * t), -0.2 * math.sin(5 * t)])


def open_loop(variant, substeps, seconds=1.0):
    p = ArmPlant(variant, PlantOptions(substeps=substeps))
    state = p.initial_state(Q0)
    for k in range(int(seconds * 1000)):
        state = p.step(state, sine_commands(k * 1e-3), 1e-3)
    return state


def test_rk4_substeps_converge(arm_variant):
    """The default step (10 RK4 substeps, 0.1 ms) is within 1e-5 rad of a 4x finer one,
    and halving the step shrinks the error."""
    reference = open_loop(arm_variant, 40)
    default = open_loop(arm_variant, PlantOptions().substeps)
    finer = open_loop(arm_variant, 20)
    err_default = np.abs(default[:3] - reference[:3]).max()
    err_finer = np.abs(finer[:3] - reference[:3]).max()
    assert err_default < 1e-5
    assert err_finer < err_default / 4


def test_held_arm_stays_at_rest(plant):
    """Initial pressures balance gravity; with the valves closed the arm does not move
    beyond the compliance of the oil."""
    state = plant.initial_state(Q0)
    for _ in range(200):
        state = plant.step(state, np.zeros(3), 1e-3)
    assert np.abs(state[:3] - Q0).max() < 2e-3
    assert np.abs(state[3:6]).max() < 0.05


def test_blocked_chamber_pressure_rise_matches_bulk_modulus(arm_variant):
    """Valve opened against a (nearly) blocked piston: dp_a/dt = beta Q_a / V_a."""
    p = ArmPlant(arm_variant, PlantOptions(substeps=10))
    state = p.initial_state(Q0)
    k = 1  # lift cylinder
    n = p.n
    a = p.actuators[k]
    state[2 * n + 4 * k + 2] = 1.0  # spool already fully open
    d = p.derivatives(state, np.array([0.0, 1.0, 0.0]))
    p_a = state[2 * n + 4 * k]
    x, _ = a.position(state[a.joint_index])
    q_a = a.valve_coefficient * math.sqrt(p.supply - p_a)
    expected = a.bulk_modulus / (a.dead_volume_a + a.area_a * x) * (q_a - a.leakage * (p_a - state[2 * n + 4 * k + 1]))
    assert d[2 * n + 4 * k] == pytest.approx(expected, rel=1e-12)


def test_spool_is_second_order_with_saturation(plant):
    state = plant.initial_state(Q0)
    n = plant.n
    d = plant.derivatives(state, np.array([1.0, 0.0, 0.0]))
    omega = plant.actuators[0].spool_omega
    assert d[2 * n + 3] == pytest.approx(omega**2)  # spool acceleration from rest
    state[2 * n + 2] = 1.0  # at the stop, pushed further: held
    assert plant.derivatives(state, np.array([2.0, 0.0, 0.0]))[2 * n + 3] == 0.0


def test_end_stop_pushes_back(plant):
    state = plant.initial_state(Q0)
    n = plant.n
    state[0] = 3.5  # slew rack past its stroke end (x = 0.3035 + 0.09 * 3.5 > 0.607)
    d = plant.derivatives(state, np.zeros(3))
    assert d[n] < -100  # a large restoring acceleration


def test_sensor_quantisation_and_filter():
    sensors = SensorModel(["revolute"], 1, 1e-3, SensorOptions(), seed=0, q0=[0.0], pressures0=[1e6, 1e6])
    q, _, _ = sensors.measure(np.array([1e-4]), np.array([0.0]), np.array([1e6, 1e6]))
    step = 2 * math.pi / 16384
    assert q[0] == pytest.approx(round(1e-4 / step) * step)
    lp = SecondOrderLowPass(1, 24.0, 1e-3)
    for _ in range(1000):
        out = lp(np.array([1.0]))
    assert out[0] == pytest.approx(1.0, abs=1e-9)


def test_same_scenario_twice_is_identical(arm_variant, arm_generated):
    from vdc_compose.sim.closed_loop import vdc_loop as _vdc

    reference = PointToPoint.through([np.array(Q0), np.array([0.1, 0.35, -1.1])], [(0.1, 0.6)])
    traces = [run(ArmPlant(arm_variant), _vdc(arm_generated, arm_variant, adapt=False), reference, 0.8, Q0, seed=4)
              for _ in range(2)]  # fmt: skip
    assert np.array_equal(traces[0].q, traces[1].q) and np.array_equal(traces[0].u, traces[1].u)


def test_baseline_p_controller_saturates_commands():
    ctl = ProportionalController([5.0, 10.0, 12.0], [0, 1, 2])
    u, status = ctl(np.zeros(3), np.zeros(3), np.zeros(6), np.array([1.0, -1.0, 0.01]), None, None)
    assert list(u) == [1.0, -1.0, pytest.approx(0.12)] and status == 0


def test_arm_tracking_matches_golden_and_beats_baseline(tmp_path):
    """The regression test: re-simulate arm_tracking through the CLI with --check."""
    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "simulate", str(FLAGSHIP), "--scenario", "arm_tracking",
         "-o", str(tmp_path / "out"), "--check"],
        cwd=REPO, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "matches" in result.stdout
    import json

    metrics = json.loads((tmp_path / "out" / "summary.json").read_text())["metrics"]
    for joint in ("slew", "lift", "tilt"):
        assert metrics[f"rmse_deg.vdc.{joint}"] < 0.5 * metrics[f"rmse_deg.baseline.{joint}"]
    for name in ("summary.json", "trace.csv", "error_lift.png"):
        assert (tmp_path / "out" / name).is_file()


def test_golden_comparison_reports_regressions():
    from vdc_compose.sim.golden import compare_metrics, compare_traces

    golden = {"rmse_deg.vdc.lift": 0.0146, "rmse_deg.vdc.tilt": 0.0196}
    assert compare_metrics(golden, dict(golden)) == []
    worse = {**golden, "rmse_deg.vdc.lift": 0.0219}
    (problem,) = compare_metrics(golden, worse)
    assert "rmse_deg.vdc.lift" in problem and "golden 0.0146" in problem and "+50" in problem
    assert compare_metrics(golden, {"rmse_deg.vdc.lift": 0.0146}) == ["metric rmse_deg.vdc.tilt: missing now"]
    trace = "time,vdc.q.lift,vdc.u.lift_cylinder\n0.000,0.3,0.1\n0.050,0.31,0.2\n"
    assert compare_traces(trace, trace) == []
    moved = trace.replace("0.31,", "0.3105,")
    (problem,) = compare_traces(trace, moved)
    assert "vdc.q.lift" in problem and "t = 0.050" in problem
    assert compare_traces(trace, trace.replace("0.2", "0.9")) == []  # commands are not compared


@pytest.mark.parametrize(
    "args, message",
    [(["--scenario", "no_such"], "unknown scenario"), (["--scenario", "floating_base_waves"], None)],
)
def test_simulate_bad_input(tmp_path, args, message):
    if message is None:  # a scenario that needs a TCP, on a joint-space variant that names none
        other = tmp_path / "other.yaml"
        other.write_text(FLAGSHIP.read_text().replace("name: hiab033_arm", "name: other_arm").replace(
            "include: modules/", f"include: {(REPO / 'variants' / 'modules').as_posix()}/"))  # fmt: skip
        variant, message = other, "floating_base_waves.yaml:10: references.tcp_waypoints: the scenario uses a TCP"
    else:
        variant = FLAGSHIP
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(variant), *args, "-o",
                             str(tmp_path / "out")], cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 2 and message in result.stderr
    assert not (tmp_path / "out").exists()


def test_floating_base_compensation_holds_the_tcp(composed_variants):
    """Short floating_base_waves: the compensated TCP error is far below the baseline's."""
    from conftest import run_shipped_scenario

    from vdc_compose.variant import load_variant

    variant = load_variant(REPO / "variants" / "hiab033_floating.yaml")
    result = run_shipped_scenario("floating_base_waves", variant, composed_variants["hiab033_floating"], 1.5)
    assert result.metrics["ratio.compensated_over_baseline"] <= 0.2
    assert result.metrics["tcp_error_rms_mm.baseline"] > 5.0  # the platform really moved the TCP


@pytest.mark.slow
def test_floating_base_waves_matches_golden(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "simulate", str(REPO / "variants" / "hiab033_floating.yaml"),
         "--scenario", "floating_base_waves", "-o", str(tmp_path / "out"), "--check"],
        cwd=REPO, capture_output=True, text=True, timeout=1800,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr


def test_float_build_tracks_the_double_build_in_closed_loop(arm_variant, arm_generated):
    """Same plant, sensors and reference: the VDC_REAL=float controller stays within 0.05 deg
    of the double one and its RMSE within 10 % (issue 6 precision check)."""
    from vdc_compose.sim.closed_loop import vdc_loop as _vdc
    from vdc_compose.sim.metrics import rmse_deg

    q0 = np.array(Q0)
    reference = PointToPoint.through([q0, np.array([0.4, 0.7, -0.7])], [(0.5, 2.5)])
    traces = {real: run(ArmPlant(arm_variant), _vdc(arm_generated, arm_variant, False, real), reference, 3.0, q0,
                        seed=2) for real in ("double", "float")}  # fmt: skip
    deviation = np.degrees(np.abs(traces["double"].q - traces["float"].q).max())
    assert deviation < 0.05
    np.testing.assert_allclose(rmse_deg(traces["float"]), rmse_deg(traces["double"]), rtol=0.1)
