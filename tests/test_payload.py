"""A payload picked up or dropped at a time: the scenario field, the plants' run-time payload
(a point mass at the TCP, no recompile), its physics against Pinocchio, the controller feeling it.

Tolerances, and why (as tests/test_compiled_plant.py, which these mirror):
- derivatives, Python vs compiled plant with a payload: relative error <= 1e-9 per block (both
  evaluate the same equations; the payload enters ABA as a combined body inertia and the
  compiled RNEA as added mass, first moment and inertia about the joint: operation order only).
- open loop 0.6 s with a pickup at 0.2 s: 1e-10 rad on positions, 1e-8 rad/s on velocities,
  1e-9 relative on pressures (the tolerances of the payload-free comparison).
- static torques and accelerations against Pinocchio with the payload appended as a body:
  1e-9 relative (one library, two ways of adding the same inertia).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from vdc_compose.scenario import ScenarioError, load_scenario  # noqa: E402
from vdc_compose.sim.plant import ArmPlant, PayloadMount  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
MODULES = REPO / "variants" / "modules"

# A loader crane nobody shipped, every name its own, with a hook block as its tool (the TCP).
HOOK_CRANE = f"""
name: timber_loader_q9
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
links:
  - {{include: {MODULES}/links/hiab033_column.yaml, name: pillar, joint: {{name: yaw}}}}
  - {{include: {MODULES}/links/hiab033_lift_boom.yaml, name: inner_boom, parent: pillar, joint: {{name: luff}}}}
  - {{include: {MODULES}/links/hiab033_tilt_boom.yaml, name: outer_boom, parent: inner_boom,
     joint: {{name: knuckle}}}}
actuators:
  - {{include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml, name: yaw_drive, joint: yaw}}
  - {{include: {MODULES}/actuators/hiab033_lift_cylinder.yaml, name: luff_cylinder, joint: luff}}
  - {{include: {MODULES}/actuators/hiab033_tilt_cylinder.yaml, name: knuckle_cylinder, joint: knuckle}}
tool:
  name: hook_block
  parent: outer_boom
  origin: {{xyz: [1.6, 0.0, 0.0], rpy: [0.3, 0.0, 0.0]}}
  inertial: {{mass: 20.0, com: [0.0, 0.0, -0.1], inertia: [[0.2, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.1]]}}
"""
NO_TOOL = HOOK_CRANE[: HOOK_CRANE.index("tool:")]  # the same crane without a tool: no TCP at all
Q0 = [0.1, 0.3, -1.2]

HOOK_ON = """name: hook_on
duration_s: 2.5
references:
  joint_waypoints:
    points:
      - {t: 0.0, q: {yaw: 0.0, luff: 0.3, knuckle: -1.2}}
payload:
  events:
    - {t_s: 0.8, mass_kg: 150.0, offset_m: [0.0, 0.0, -0.3]}
controllers:
  - {kind: vdc, name: blind}
  - {kind: vdc, name: learning, adapt: true}
metrics:
  - max_error_deg
  - {steady_state_error: luff, windows: [[0.3, 0.8]], label: before_deg}
  - {steady_state_error: luff, windows: [[2.0, 2.5]], label: loaded_deg}
  - {learned: theta_hat.hook_block, run: learning, label: hook}
acceptance:
  - loaded_deg.blind > 10 * before_deg.blind
"""


@pytest.fixture(scope="module")
def crane_files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("hook_crane")
    files = {"crane": folder / "timber_loader_q9.yaml", "no_tool": folder / "timber_loader_bare.yaml",
             "scenario": folder / "hook_on.yaml"}  # fmt: skip
    files["crane"].write_text(HOOK_CRANE)
    files["no_tool"].write_text(NO_TOOL.replace("name: timber_loader_q9", "name: timber_loader_bare"))
    files["scenario"].write_text(HOOK_ON)
    return files


@pytest.fixture(scope="module")
def crane(crane_files):
    from vdc_compose.variant import load_variant

    return load_variant(crane_files["crane"])


MOUNT = PayloadMount("hook_block", (0.0, 0.05, -0.2))  # a point of the tool frame, not of a link


@pytest.fixture(scope="module")
def plants(crane):
    from vdc_compose.sim.compiled_plant import CompiledArmPlant

    return ArmPlant(crane, payload_mount=MOUNT), CompiledArmPlant(crane, payload_mount=MOUNT)


def _random_state(plant: ArmPlant, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    links = plant.variant.links
    q = rng.uniform([link.joint.limits.lower for link in links], [link.joint.limits.upper for link in links])
    hydraulics = []
    for _ in plant.actuators:
        hydraulics += [rng.uniform(plant.tank, plant.supply), rng.uniform(plant.tank, plant.supply),
                       rng.uniform(-1.2, 1.2), rng.uniform(-50.0, 50.0)]  # fmt: skip
    return np.concatenate([q, rng.uniform(-0.5, 0.5, plant.n), hydraulics]), rng.uniform(-1.5, 1.5, 3)


def _block_error(expected: np.ndarray, actual: np.ndarray, n: int) -> float:
    blocks = [slice(0, n), slice(n, 2 * n)] + [slice(i, i + 1) for i in range(2 * n, expected.size)]
    return max(np.abs(expected[b] - actual[b]).max() / max(np.abs(expected[b]).max(), 1e-300) for b in blocks)


# -- the plants ----------------------------------------------------------------------------


def test_python_and_compiled_plants_agree_with_payloads_of_any_mass(plants):
    """Random states, payload masses and offsets: same derivatives, the same library (no
    recompile), and the payload really changes the accelerations."""
    from vdc_compose.sim import compiled_plant

    python, compiled = plants
    library, compiles = compiled.library_path, compiled_plant.COMPILES["count"]
    rng = np.random.default_rng(11)
    worst, moved = 0.0, 0.0
    for _ in range(60):
        state, command = _random_state(python, rng)
        mass, offset = rng.uniform(0.0, 400.0), rng.uniform(-0.5, 0.5, 3)
        for plant in plants:
            plant.set_payload(mass, offset)
        loaded = python.derivatives(state, command)
        worst = max(worst, _block_error(loaded, compiled.derivatives(state, command), python.n))
        for plant in plants:
            plant.set_payload(0.0)
        moved = max(moved, np.abs(loaded[3:6] - python.derivatives(state, command)[3:6]).max())
        worst = max(worst, _block_error(python.derivatives(state, command), compiled.derivatives(state, command), 3))
    assert worst <= 1e-9
    assert moved > 1.0  # rad/s^2: the payload is felt
    assert compiled.library_path == library and compiled_plant.COMPILES["count"] == compiles


def test_a_dropped_payload_restores_the_plant_exactly(plants, crane):
    """After pickup and drop the compiled parameter vector is the one it started with; the
    payload entries are parameters of the library even at 0 kg, the topology of a plant
    without a mount keeps its layout (the vector only grows by the 4 payload entries)."""
    from vdc_compose.sim.compiled_plant import CompiledArmPlant

    _, compiled = plants
    compiled.set_payload(0.0)
    start = compiled.parameters.copy()
    compiled.set_payload(150.0, (0.1, 0.0, 0.0))
    assert not np.array_equal(compiled.parameters, start)
    compiled.set_payload(0.0)
    assert np.array_equal(compiled.parameters, start)
    plain = CompiledArmPlant(crane)
    assert compiled.parameters.size == plain.parameters.size + 4
    assert [entry for entry in compiled._layout if entry[0][0] != "payload"] == plain._layout


def test_open_loop_with_a_pickup_matches(plants, crane):
    """0.6 s, pickup at 0.2 s between two periods on both plants: the same trajectory, and not the
    trajectory of the plant without the payload."""
    from vdc_compose.sim.compiled_plant import CompiledArmPlant

    python, compiled = plants
    unloaded = CompiledArmPlant(crane, payload_mount=MOUNT)  # the same library, no payload
    runs = [python, compiled, unloaded]
    states = [python.initial_state(Q0)] * 3
    python.set_payload(0.0)
    compiled.set_payload(0.0)
    for k in range(600):
        if k == 200:
            python.set_payload(150.0, (0.0, 0.0, -0.3))
            compiled.set_payload(150.0, (0.0, 0.0, -0.3))
        command = np.array([0.2 * math.sin(3 * k * 1e-3), 0.1, -0.1])
        states = [plant.step(state, command, 1e-3) for plant, state in zip(runs, states)]
    python.set_payload(0.0)
    compiled.set_payload(0.0)
    a, b, c = states
    n = python.n
    assert np.abs(a[:n] - b[:n]).max() <= 1e-10 and np.abs(a[n : 2 * n] - b[n : 2 * n]).max() <= 1e-8
    pressures = np.r_[2 * n : a.size].reshape(-1, 4)[:, :2].ravel()
    assert np.abs((a[pressures] - b[pressures]) / a[pressures]).max() <= 1e-9
    assert np.abs(a[:n] - c[:n]).max() > 1e-3  # rad: the payload moved the arm


def _with_payload_body(model, joint: int, mass: float, point: np.ndarray):
    """An independent Pinocchio model: the payload appended as a body of its own at ``point``."""
    import pinocchio as pin

    loaded = model.copy()
    loaded.appendBodyToJoint(joint, pin.Inertia(mass, np.zeros(3), np.zeros((3, 3))), pin.SE3(np.eye(3), point))
    return loaded


def test_static_holding_torque_grows_by_m_g_lever(crane):
    """At rest the torque that holds the arm grows by the payload's weight times its lever:
    -m a_j . (r x g) per revolute joint, r from the joint axis to the payload; the same as
    Pinocchio's rnea with the payload appended as a body at the TCP."""
    import pinocchio as pin

    plant = ArmPlant(crane, payload_mount=MOUNT)
    reference = ArmPlant(crane)  # no mount: the nominal plant
    mass = 150.0
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(*zip(*[(link.joint.limits.lower, link.joint.limits.upper) for link in crane.links]))
        plant.set_payload(mass)
        loaded = plant._gravity_torque(q)
        model, data = reference.model, reference.model.createData()
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        tcp = data.oMf[model.getFrameId("hook_block")].act(np.array(MOUNT.offset))
        gravity = np.array(crane.base.gravity)
        for j in range(3):
            joint = data.oMi[j + 1]
            axis = joint.rotation @ np.array(crane.links[j].joint.axis)
            lever = tcp - joint.translation
            expected = -mass * axis @ np.cross(lever, gravity)
            assert loaded[j] - reference._gravity_torque(q)[j] == pytest.approx(expected, rel=1e-9, abs=1e-9)
        appended = _with_payload_body(model, plant.payload_joint, mass, plant.payload_point)
        rnea = pin.rnea(appended, appended.createData(), q, np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(loaded, rnea, rtol=1e-9, atol=1e-9)
        # and in motion: the plant's forward dynamics is ABA on the appended model
        dq, tau = rng.uniform(-0.5, 0.5, 3), rng.uniform(-2e4, 2e4, 3)
        expected = pin.aba(appended, appended.createData(), q, dq, tau)
        np.testing.assert_allclose(plant.joint_acceleration(q, dq, tau), expected, rtol=1e-9,
                                   atol=1e-9 * np.abs(expected).max())  # fmt: skip
    assert abs(loaded[1]) > abs(reference._gravity_torque(q)[1]) + 1e3  # N m: a real load on the luff joint


def test_the_platform_plant_carries_a_payload_and_finds_a_tool_tcp(crane):
    """The arm on a moving platform: the payload enters both of its models (Python and
    compiled agree), and ``tcp_inertial`` finds a TCP on the tool frame (not a link)."""
    from vdc_compose.sim.compiled_platform import CompiledPlatformArmPlant
    from vdc_compose.sim.kinematics import TcpKinematics
    from vdc_compose.sim.platform import PlatformArmPlant, PlatformMotion, _rotation

    motion = PlatformMotion((0.05, 0.3), (0.03, 0.2), (0.05, 0.5))
    python = PlatformArmPlant(crane, payload_mount=MOUNT, motion=motion)
    compiled = CompiledPlatformArmPlant(crane, payload_mount=MOUNT, motion=motion)
    rng = np.random.default_rng(4)
    for _ in range(8):
        state, command = _random_state(python, rng)
        t, mass = rng.uniform(0.0, 5.0), rng.uniform(0.0, 300.0)
        for plant in (python, compiled):
            plant.set_payload(mass)
            plant.time = t
        assert _block_error(python.derivatives(state, command), compiled.derivatives(state, command), 3) <= 1e-9
    python.set_payload(0.0)
    held = python.derivatives(state, command)[3:6]
    python.set_payload(200.0)
    assert np.abs(python.derivatives(state, command)[3:6] - held).max() > 1.0
    q, t = np.array(Q0), 1.3
    pose = motion.pose(t)
    fixed = TcpKinematics(crane, "hook_block", (0.0, 0.0, -0.4)).positions(q[None, :])[0]
    np.testing.assert_allclose(python.tcp_inertial(q, t, "hook_block", (0.0, 0.0, -0.4)),
                               pose[:3] + _rotation(pose[3:]) @ fixed, atol=1e-12)  # fmt: skip


def test_the_gear_backlash_plant_carries_a_payload():
    """The geared plant (a true gap in the rack and pinion) shares the arm's rigid body: the
    payload is felt there too, the same in both plants."""
    from vdc_compose.sim.compiled_plant import make_arm_plant
    from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS
    from vdc_compose.sim.plant import PlantOptions
    from vdc_compose.variant import load_variant

    variant = load_variant(REPO / "variants" / "hiab033_backlash.yaml")
    mount = PayloadMount(variant.links[-1].name, (1.0, 0.0, 0.0))
    options = PlantOptions(substeps=BACKLASH_SUBSTEPS)
    python, compiled = (make_arm_plant(variant, options, kind, "gear_backlash", payload_mount=mount)
                        for kind in ("python", "compiled"))  # fmt: skip
    state = python.initial_state(np.clip(Q0, *zip(*[(l.joint.limits.lower, l.joint.limits.upper)
                                                    for l in variant.links])))  # fmt: skip
    command = np.full(len(python.actuators), 0.1)
    before = python.derivatives(state, command)
    for plant in (python, compiled):
        plant.set_payload(120.0)
    loaded = python.derivatives(state, command)
    assert _block_error(loaded, compiled.derivatives(state, command), python.n) <= 1e-9
    assert np.abs(loaded[python.n : 2 * python.n] - before[python.n : 2 * python.n]).max() > 0.1


def test_run_applies_events_between_periods(plants):
    """closed_loop.run calls an event's action before period k's sensors are read."""
    from vdc_compose.sim.closed_loop import ProportionalController, run

    _, compiled = plants
    compiled.set_payload(0.0)
    seen = []
    controller = ProportionalController([5.0, 5.0, 5.0], [0, 1, 2])
    hold = lambda t: (np.array(Q0), np.zeros(3), np.zeros(3))  # noqa: E731
    trace = run(compiled, controller, hold, 0.01, Q0, events={3: lambda t, state: seen.append(t),
                                                              7: lambda t, state: compiled.set_payload(80.0)})  # fmt: skip
    assert seen == [pytest.approx(0.003)] and compiled.payload_mass == 80.0 and trace.time.size == 10
    compiled.set_payload(0.0)


# -- the scenario --------------------------------------------------------------------------


def _feels_and_learns(result, learned: str, nominal: float, frame: str) -> None:
    """The blind VDC's error on the second joint grows by more than 10x at the pickup (0.8 s);
    with adaptation on, the learned mass only climbs from its nominal value after it."""
    metrics = result.metrics
    assert result.acceptance == {"loaded_deg.blind > 10 * before_deg.blind": True}
    assert metrics["loaded_deg.learning"] < metrics["loaded_deg.blind"]
    mass = result.runs["learning"].signals[f"theta_hat.{learned}.m"]
    assert mass[799] == pytest.approx(nominal, rel=5e-3)  # nothing to learn before the pickup
    assert metrics["hook_final.m"] > mass[799] + 1.0  # kg in 1.7 s: toward the load
    assert np.all(np.diff(mass[800:]) > -1e-6)  # it only climbs while the load hangs there
    assert result.series["payload"][1]["plant (not told to the controllers)"][1][[799, 800]].tolist() == [0.0, 150.0]
    assert any(f"payload at {frame}" in note for note in result.notes)


@pytest.mark.slow  # composing (proving) the crane written here is most of its 15-25 s
def test_vdc_feels_the_pickup_and_adaptation_learns_it(crane_files, crane, tmp_path):
    """The scenario written here on the crane written here: the payload rides at its tool (the
    hook block), whose learned mass climbs from its nominal 20 kg (measured +2.1 kg in 1.7 s:
    its rate is 1e-2 of the squared band, 10 kg)."""
    from vdc_compose.pipeline import compose
    from vdc_compose.sim.scenario_run import run_scenario

    generated = compose(crane_files["crane"], tmp_path).target
    result = run_scenario(load_scenario(crane_files["scenario"]), crane, generated)
    _feels_and_learns(result, "hook_block", 20.0, "hook_block")


def test_vdc_on_the_flagship_feels_the_pickup_and_adaptation_learns_it(arm_variant, arm_generated, tmp_path):
    """The same scenario renamed for the flagship (composed once per session), holding its TCP,
    the payload at the TCP the scenario names on the tilt boom: its learned mass climbs from 54.6 kg."""
    from vdc_compose.sim.scenario_run import run_scenario

    text = HOOK_ON.replace("yaw", "slew").replace("luff", "lift").replace("knuckle", "tilt")
    # TCP waypoints (a hold): the learned metric once failed on a scenario without joint waypoints
    text = text.replace("  joint_waypoints:\n    points:\n      - {t: 0.0, q: {slew: 0.0, lift: 0.3, tilt: -1.2}}\n",
                        "  tcp_waypoints: {relative: true, solve: [lift, tilt], axes: [x, z], points: [{t: 0.0}]}\n"
                        "initial_q: {slew: 0.0, lift: 0.3, tilt: -1.2}\n")  # fmt: skip
    assert "tcp_waypoints" in text
    text = (
        text.replace("theta_hat.hook_block", "theta_hat.tilt_boom")
        + "tcp: {link: tilt_boom, offset: [1.6, 0.0, 0.0]}\n"
    )
    path = tmp_path / "hook_on_flagship.yaml"
    path.write_text(text)
    result = run_scenario(load_scenario(path), arm_variant, arm_generated)
    _feels_and_learns(result, "tilt_boom", 54.59, "tilt_boom")


SCENARIO_MISTAKES = {
    "time_after_the_end": ("{t_s: 0.8,", "{t_s: 2.5,", "payload.events[0].t_s", "not inside the run"),
    "negative_mass": ("mass_kg: 150.0", "mass_kg: -5.0", "payload.events[0].mass_kg", "greater than or equal to 0"),
    "nan_mass": ("mass_kg: 150.0", "mass_kg: .nan", "payload.events[0].mass_kg", "must be a finite number"),
    "infinite_offset": (
        "[0.0, 0.0, -0.3]",
        "[0.0, .inf, -0.3]",
        "payload.events[0].offset_m[1]",
        "must be a finite number",
    ),
    "out_of_order": (
        "offset_m: [0.0, 0.0, -0.3]}",
        "offset_m: [0.0, 0.0, -0.3]}\n    - {t_s: 0.5, mass_kg: 0.0}",
        "payload.events[1].t_s",
        "does not come after event 0",
    ),
    "no_events": (
        "payload:\n  events:\n    - {t_s: 0.8, mass_kg: 150.0, offset_m: [0.0, 0.0, -0.3]}",
        "payload:\n  events: []",
        "payload.events",
        "at least 1 item",
    ),
    "hsea_plant": ("controllers:", "plant: {model: hsea}\ncontrollers:", "payload", "hsea plant"),
}


@pytest.mark.parametrize("case", sorted(SCENARIO_MISTAKES))
def test_a_payload_mistake_names_file_line_and_field(tmp_path, case):
    old, new, field, reason = SCENARIO_MISTAKES[case]
    assert old in HOOK_ON
    path = tmp_path / "hook_on.yaml"
    path.write_text(HOOK_ON.replace(old, new, 1))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:") and f": {field}: " in message and reason in message, message
    line = int(message.split(":")[1])
    assert "payload" in path.read_text().split("\n")[line - 1] or line > 6, message


def _simulate(variant: Path, scenario: Path, out: Path):
    return subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(variant), "--scenario", str(scenario),
                           "-o", str(out)], capture_output=True, text=True, cwd=REPO, timeout=600)  # fmt: skip


def test_a_nan_payload_is_exit_2_and_nothing_is_written(crane_files, tmp_path):
    scenario = tmp_path / "nan_payload.yaml"
    scenario.write_text(HOOK_ON.replace("mass_kg: 150.0", "mass_kg: .nan"))
    result = _simulate(crane_files["crane"], scenario, tmp_path / "out")
    assert result.returncode == 2, result.stderr
    assert "nan_payload.yaml:9: payload.events[0].mass_kg: must be a finite number" in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_a_payload_on_a_variant_without_a_tcp_is_exit_2_and_nothing_is_written(crane_files, tmp_path):
    result = _simulate(crane_files["no_tool"], crane_files["scenario"], tmp_path / "out")
    assert result.returncode == 2, result.stderr
    assert "hook_on.yaml:8: payload.at: the payload rides at the TCP and variant 'timber_loader_bare' has none" \
        in result.stderr, result.stderr  # fmt: skip
    assert "give tcp: {link: NAME" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_a_scenario_tcp_that_is_no_frame_of_the_variant_is_refused(crane_files, crane, tmp_path):
    from vdc_compose.sim.scenario_run import bind

    path = tmp_path / "hook_on.yaml"
    path.write_text(HOOK_ON + "tcp: {link: jib_tip, offset: [0.5, 0.0, 0.0]}\n")
    message = (r"hook_on.yaml:20: tcp.link: 'jib_tip' is not a link or tool of variant 'timber_loader_q9' "
               r"\(its links and tool: pillar, inner_boom, outer_boom, hook_block\)")  # fmt: skip
    with pytest.raises(ScenarioError, match=message):
        bind(load_scenario(path), crane)
    path.write_text(HOOK_ON + "tcp: {link: outer_boom, offset: [1.6, 0.0, 0.0]}\n")
    assert bind(load_scenario(path), crane).payload.mount == PayloadMount("outer_boom", (1.6, 0.0, 0.0))


@pytest.mark.slow
def test_payload_pickup_matches_its_golden_and_acceptance(tmp_path):
    """The shipped flagship scenario (hiab033_arm, 2 runs x 10 s) against tests/golden/payload_pickup."""
    flagship = REPO / "variants" / "hiab033_arm.yaml"
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(flagship), "--scenario",
                             "payload_pickup", "-o", str(tmp_path / "out"), "--check"], cwd=REPO, capture_output=True,
                            text=True, timeout=1800)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "matches" in result.stdout and (tmp_path / "out" / "payload.png").is_file()
