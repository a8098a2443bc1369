"""The closed loop in C blocks (sim/block_loop.py) against the Python loop, its reference:
the same traces to the last bit on a variant and a scenario written here, with events
between periods, time-only hooks, and the reference tables equal to the per-tick calls."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vdc_compose.sim import block_loop, closed_loop
from vdc_compose.sim.closed_loop import LOOP_KIND, TickSignals, VdcLoopController, run
from vdc_compose.sim.trajectories import PointToPoint, Ramps, reference_table

REPO = Path(__file__).resolve().parents[1]
MODULES = REPO / "variants" / "modules"

# The flagship's parts under names nothing shipped uses, a heavier boom, another supply.
HARBOUR = f"""
name: harbour_crane_t3
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: 22.0e6, tank_pressure: 0.0}}
links:
  - include: {MODULES}/links/hiab033_column.yaml
    name: pedestal
    joint: {{name: swivel}}
  - include: {MODULES}/links/hiab033_lift_boom.yaml
    name: luffing_boom
    parent: pedestal
    joint: {{name: luff}}
    inertial: {{mass: 340.0}}
  - include: {MODULES}/links/hiab033_tilt_boom.yaml
    name: knuckle_boom
    parent: luffing_boom
    joint: {{name: knuckle}}
actuators:
  - {{include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml, name: swivel_drive, joint: swivel}}
  - {{include: {MODULES}/actuators/hiab033_lift_cylinder.yaml, name: luff_ram, joint: luff}}
  - {{include: {MODULES}/actuators/hiab033_tilt_cylinder.yaml, name: knuckle_ram, joint: knuckle}}
"""
SCENARIO = """name: luff_and_swivel
duration_s: 2.5
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {swivel: 0.0, luff: 0.3, knuckle: -0.9}}
      - {t: 0.2}
      - {t: 1.7, q: {swivel: 0.3, luff: 0.5, knuckle: -0.6}}
  sines: [{joint: knuckle, amplitude: 0.02, frequency_hz: 1.5, start_s: 0.4}]
controllers:
  - {kind: vdc, name: adaptive, adapt: true, plant: {mass_scale: 1.1, valve_scale: 0.95}}
  - {kind: p_baseline, name: joint_p, gains: {swivel: 4.0, luff: 9.0, knuckle: 11.0}}
metrics: [rmse_deg, max_error_deg]
"""
# Equal means equal: every recorded double and status word, and every metric.
TOLERANCE = 0.0


@pytest.fixture(scope="module")
def harbour(tmp_path_factory):
    from vdc_compose.pipeline import compose
    from vdc_compose.scenario import load_scenario
    from vdc_compose.variant import load_variant

    folder = tmp_path_factory.mktemp("harbour")
    (folder / "harbour_crane_t3.yaml").write_text(HARBOUR)
    (folder / "luff_and_swivel.yaml").write_text(SCENARIO)
    variant = load_variant(folder / "harbour_crane_t3.yaml")
    generated = compose(folder / "harbour_crane_t3.yaml", folder / "generated").target
    return variant, generated, load_scenario(folder / "luff_and_swivel.yaml")


def _both(function):
    """``function()`` with the Python loop, then with the block loop."""
    out = {}
    for kind in ("python", "auto"):
        token = LOOP_KIND.set(kind)
        try:
            out[kind] = function()
        finally:
            LOOP_KIND.reset(token)
    return out["python"], out["auto"]


def _assert_same(a: closed_loop.Trace, b: closed_loop.Trace) -> None:
    for name in ("time", "q", "q_d", "u", "pressures", "status"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.dtype == y.dtype, name
        assert np.max(np.abs(x - y), initial=0.0) <= TOLERANCE, name
    assert a.signals.keys() == b.signals.keys()
    for name in a.signals:
        assert np.max(np.abs(a.signals[name] - b.signals[name]), initial=0.0) <= TOLERANCE, name


def test_a_scenario_written_here_gives_the_same_traces_in_both_loops(harbour, monkeypatch):
    from vdc_compose.sim.scenario_run import run_scenario

    variant, generated, scenario = harbour
    used = []
    original = block_loop.BlockLoop.run
    monkeypatch.setattr(block_loop.BlockLoop, "run", lambda self, *a, **k: used.append(self.kind) or
                        original(self, *a, **k))  # fmt: skip
    python, blocks = _both(lambda: run_scenario(scenario, variant, generated))
    assert used == [0, 1]  # the generated controller and the P baseline both ran in C blocks
    assert python.metrics == blocks.metrics
    for name in python.runs:
        _assert_same(python.runs[name], blocks.runs[name])


def _loop(variant, generated, **options):
    from vdc_compose.sim.compiled_plant import make_arm_plant

    plant = make_arm_plant(variant, kind="compiled")
    loop = closed_loop.vdc_loop(generated, variant, adapt=True)
    controller = VdcLoopController(loop.controller, loop.joints, loop.actuators, loop.supply, loop.tank,
                                   tick=options.get("tick"))  # fmt: skip
    reference = PointToPoint.through([np.array([0.0, 0.3, -0.9]), np.array([0.2, 0.45, -0.7])], [(0.1, 0.9)])
    return plant, controller, reference


def test_an_event_between_periods_is_applied_at_its_tick_in_both_loops(harbour):
    """A payload-like event: a plant parameter changes between two periods (the block loop
    ends a block there), here the valve coefficient of one actuator, at a tick that is not a
    block boundary."""
    variant, generated, _ = harbour
    tick_of_change = 1234
    seen = []

    def simulate():
        plant, controller, reference = _loop(variant, generated)

        def weaker_valve(t, state):
            seen.append((t, state[0]))
            plant.actuators[1].valve_coefficient *= 0.5
            plant.repack()

        return run(plant, controller, reference, 2.0, np.array([0.0, 0.3, -0.9]),
                   events={tick_of_change: weaker_valve}, outputs=("tau_r.luff",))  # fmt: skip

    python, blocks = _both(simulate)
    _assert_same(python, blocks)
    assert seen[0] == seen[1] and seen[0][0] == pytest.approx(1.234)
    plant, controller, reference = _loop(variant, generated)
    plain = run(plant, controller, reference, 2.0, np.array([0.0, 0.3, -0.9]), outputs=("tau_r.luff",))
    k = tick_of_change
    assert np.array_equal(plain.u[: k + 1], blocks.u[: k + 1])
    assert not np.array_equal(plain.u[k + 1 :], blocks.u[k + 1 :])


def test_a_time_only_hook_without_a_table_is_called_ahead_and_matches(harbour):
    """A hook that sets the references by name (as a Cartesian controller's), declared
    time_only: the block loop calls it per tick ahead with no state, and the traces agree."""
    variant, generated, _ = harbour
    joints = [link.joint.name for link in variant.links]
    calls = {"state": []}

    def simulate():
        tick = TickSignals()
        plant, controller, _ = _loop(variant, generated, tick=tick)

        def hook(t, state):
            calls["state"].append(state is None)
            refs = {}
            for j, name in enumerate(joints):
                refs[f"q_d.{name}"] = [0.0, 0.3, -0.9][j] + 0.05 * math.sin(3.0 * t + j)
                refs[f"dq_d.{name}"] = 0.15 * math.cos(3.0 * t + j)
                refs[f"ddq_d.{name}"] = -0.45 * math.sin(3.0 * t + j)
            tick.references = refs

        hook.time_only = True
        hold = PointToPoint.through([np.array([0.0, 0.3, -0.9])] * 2, [(0.0, 1.0)])
        return run(plant, controller, hold, 1.2, np.array([0.0, 0.3, -0.9]), on_tick=hook)

    python, blocks = _both(simulate)
    _assert_same(python, blocks)
    n = len(python.time)
    assert calls["state"][:n] == [False] * n and all(calls["state"][n:])  # the block loop: state None
    assert np.ptp(blocks.q[:, 2]) > 0.05  # the hook's references were followed


def test_a_hook_that_reads_the_state_keeps_the_python_loop(harbour):
    variant, generated, _ = harbour
    plant, controller, _ = _loop(variant, generated)
    kind = closed_loop._controller_kind
    assert block_loop.plan(plant, controller, lambda t, state: None, kind(controller), 3) is None
    assert block_loop.plan(plant, controller, None, kind(controller), 3).kind == 0  # the generated step in C
    recorder = type("Recorder", (VdcLoopController,), {})  # not the loop's own class: its step may differ
    controller.__class__ = recorder
    assert block_loop.plan(plant, controller, None, kind(controller), 3).kind == 2  # called back from C


class _DampedJointP:
    """A controller in Python that reads a gain its time-only hook sets every tick (as the tip
    baseline reads the TCP references)."""

    def __init__(self, tick: dict):
        self.tick = tick
        self.calls = 0

    def __call__(self, q, dq, pressures, q_d, dq_d, ddq_d):
        self.calls += 1
        u = self.tick["gain"] * (q_d - q) - 0.05 * dq + 1e-9 * (pressures[0] - pressures[1])
        return np.clip(u, -1.0, 1.0), int(self.calls % 3)


def test_a_controller_in_python_is_called_back_from_the_blocks_and_matches(harbour):
    variant, generated, _ = harbour
    from vdc_compose.sim.compiled_plant import make_arm_plant

    reference = PointToPoint.through([np.array([0.0, 0.3, -0.9]), np.array([0.2, 0.45, -0.7])], [(0.1, 0.9)])

    def simulate():
        tick = {}

        def hook(t, state):
            tick["gain"] = 6.0 + math.sin(2.0 * t)

        hook.time_only = True
        plant = make_arm_plant(variant, kind="compiled")
        return run(plant, _DampedJointP(tick), reference, 1.5, np.array([0.0, 0.3, -0.9]), on_tick=hook,
                   events={777: lambda t, state: None})  # fmt: skip

    python, blocks = _both(simulate)
    _assert_same(python, blocks)
    assert set(blocks.status.tolist()) == {0, 1, 2} and np.ptp(blocks.q[:, 1]) > 0.05


@pytest.mark.parametrize("kind", [PointToPoint, Ramps])
def test_reference_tables_equal_the_calls(kind):
    reference = kind.through([np.array([0.0, 0.3]), np.array([0.4, -0.2]), np.array([0.4, 0.1])],
                             [(0.25, 1.3), (1.7, 2.05)])  # fmt: skip
    times = np.arange(2600) * 1e-3
    table = reference_table(reference, times)
    calls = reference_table(lambda t: reference(t), times)  # the per-call fallback
    for column in range(3):
        assert np.array_equal(table[column], calls[column])
    assert np.array_equal(table[0][-1], [0.4, 0.1]) and not table[1][-1].any()


def test_sine_and_hold_tables_equal_the_calls():
    from vdc_compose.sim.scenario_run import Hold, Sines

    base = PointToPoint.through([np.array([0.0, 0.3]), np.array([0.4, -0.2])], [(0.5, 1.5)])
    times = np.arange(2000) * 1e-3
    for reference in (Sines(base, ((1, 0.03, 2 * math.pi * 1.3, 0.7),)), Hold(np.array([0.1, -0.4]))):
        table = reference_table(reference, times)
        calls = reference_table(lambda t, r=reference: r(t), times)
        for column in range(3):
            assert np.array_equal(table[column], calls[column])


def test_platform_poses_equal_the_calls():
    from vdc_compose.sim.platform import PlatformMotion

    motion = PlatformMotion((math.radians(3.0), 0.3), (math.radians(2.0), 0.2), (0.05, 0.5))
    times = np.arange(3000) * 1e-3
    assert np.array_equal(motion.poses(times), np.array([motion.pose(t) for t in times.tolist()]))


def test_a_python_controller_may_take_a_reference_that_is_not_the_joints(harbour):
    """The loop passes ``reference(t)`` to the controller as it is: a Python controller may
    follow e.g. a TCP (P-I's tip baseline in benchmarks/p1_antisway.py), here two numbers."""
    variant, generated, _ = harbour
    from vdc_compose.sim.compiled_plant import make_arm_plant

    target = Ramps.through([np.array([0.3, -0.9]), np.array([0.4, -0.7])], [(0.2, 1.0)])

    def two_joints(q, dq, pressures, x_d, dx_d, ddx_d):
        return np.clip([0.0, 8.0 * (x_d[0] - q[1]), 9.0 * (x_d[1] - q[2])], -1.0, 1.0), 0

    def simulate():
        plant = make_arm_plant(variant, kind="compiled")
        return run(plant, two_joints, target, 1.2, np.array([0.0, 0.3, -0.9]))

    python, blocks = _both(simulate)
    _assert_same(python, blocks)
    assert blocks.q_d.shape == (1200, 2) and blocks.q[-1, 1] > 0.33


# slow: two CLI simulations (22 s); the loops' equality is checked in process above
@pytest.mark.slow
def test_simulate_python_loop_writes_the_same_files(harbour, tmp_path):
    """``simulate --python-loop``: the reference loop from the command line, the same
    summary metrics and trace as the default C blocks."""
    import json
    import subprocess
    import sys

    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "harbour_crane_t3.yaml").write_text(HARBOUR)
    short = SCENARIO.replace("duration_s: 2.5", "duration_s: 0.8").replace("t: 1.7", "t: 0.7")
    (folder / "short.yaml").write_text(short)
    outs = {}
    for flag in ([], ["--python-loop"]):
        out = tmp_path / ("python" if flag else "blocks")
        result = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", folder / "harbour_crane_t3.yaml",
                                 "--scenario", folder / "short.yaml", "-o", out, *flag], capture_output=True,
                                text=True, cwd=REPO, timeout=600)  # fmt: skip
        assert result.returncode == 0, result.stderr
        outs[bool(flag)] = out
    blocks, python = (json.loads((outs[k] / "summary.json").read_text()) for k in (False, True))
    assert blocks["metrics"] == python["metrics"] and len(blocks["metrics"]) >= 6
    assert (outs[False] / "trace.csv").read_bytes() == (outs[True] / "trace.csv").read_bytes()
