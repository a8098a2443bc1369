"""The helical rotary actuator and the 3-DOF spherical wrist (P-IV): hiab033_wrist.

Checks the wrist chain against Pinocchio, the helical transmission against P-IV eqs.
12-14 / 55-57 (in the controller and in the plant), the certificate (proven, quickly, and
refuting a helical transmission that is not power preserving, naming the port), the
backlash inverse reused on a helical joint, the generated step's stack, the closed loop
against the P baseline, and the 6-DOF pose reference law (cartesian_pose). The malformed
wrist fixtures are cases of test_malformed_variants.py.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import VARIANTS
from test_prove import failures, rewrite_output

from vdc_compose.pipeline import compose, derive_variant
from vdc_compose.prove import prove
from vdc_compose.variant import load_variant

WRIST = VARIANTS / "hiab033_wrist.yaml"
WRIST_JOINTS = ("wrist_roll", "wrist_pitch", "wrist_rotate")
HELICAL = ("wrist_roll_actuator", "wrist_pitch_actuator", "wrist_rotate_actuator")


@pytest.fixture(scope="module")
def wrist_generated(composed_variants) -> Path:
    return composed_variants["hiab033_wrist"]


@pytest.fixture
def derivation():
    return derive_variant(WRIST)  # fresh per test: mutations edit it in place


# -- the wrist chain against Pinocchio ----------------------------------------------------


def test_wrist_chain_and_gripper_match_pinocchio_rnea(wrist_generated):
    """Joint-space references with q_d = q, dq_d = dq, ddq_d = ddq give V_r = V and
    dV_r/dt = dV/dt (the wrist's backlash inverses at [1, 0, 0] without their switch offset and
    jump, where P-II eq. 62 is the joint-space law), so tau_r of all six joints is the inverse dynamics of arm + wrist +
    gripper (Pinocchio RNEA on the URDF export, gravity included)."""
    pin = pytest.importorskip("pinocchio")
    from vdc_compose import Controller
    from vdc_compose.urdf import to_urdf

    variant = load_variant(WRIST)
    controller = Controller(wrist_generated)
    for joint in WRIST_JOINTS:  # the backlash inverse reduced exactly to the joint-space law:
        group = f"references.backlash_{joint}"  # theta_bc = [1, 0, 0], x_o = 0, c_k = 0
        width, _, selective, _ = controller.get_param(f"{group}_switch")
        controller.set_param(f"{group}_switch", [width, 0.0, selective, 0.0])
    assert controller.reset() == 0
    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    joints = [link.joint for link in variant.links]
    index = [model.joints[model.getJointId(j.name)].idx_q for j in joints]
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(80):
        q = np.array([rng.uniform(j.limits.lower, j.limits.upper) for j in joints])
        dq, ddq = rng.uniform(-1, 1, len(joints)), rng.uniform(-3, 3, len(joints))
        sensors = {name: 5.0e6 for name in controller.sensor_names}
        sensors.update({"p_s": 20.0e6, "p_t": 0.0})
        references = {}
        for j, qi, dqi, ddqi in zip(joints, q, dq, ddq):
            sensors[f"q.{j.name}"], sensors[f"dq.{j.name}"] = qi, dqi
            references.update({f"q_d.{j.name}": qi, f"dq_d.{j.name}": dqi, f"ddq_d.{j.name}": ddqi})
        out = controller.step(sensors, references)
        ours = np.array([out[f"tau_r.{j.name}"] for j in joints])
        qq, vv, aa = (np.zeros(model.nq) for _ in range(3))
        qq[index], vv[index], aa[index] = q, dq, ddq
        ref = pin.rnea(model, data, qq, vv, aa)[index]
        scale = np.maximum(np.abs(ref), 1e-6 * np.abs(ref).max())
        worst = max(worst, float(np.max(np.abs(ours - ref) / scale)))
    assert worst < 1e-8
    total = sum(inertia.mass for inertia in model.inertias)
    wrist = sum(link.inertial.mass for link in variant.links if link.joint.name in WRIST_JOINTS)
    assert wrist == pytest.approx(200.0)  # P-IV sec. 6: wrist mass 200 kg
    assert total == pytest.approx(sum(link.inertial.mass for link in variant.links) + 90.0)


def test_wrist_axes_meet_in_one_point():
    """A spherical wrist: the three joint axes intersect (Pinocchio forward kinematics)."""
    pin = pytest.importorskip("pinocchio")
    from vdc_compose.urdf import to_urdf

    variant = load_variant(WRIST)
    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = np.array([rng.uniform(j.limits.lower, j.limits.upper) for j in (l.joint for l in variant.links)])
        pin.forwardKinematics(model, data, q)
        lines = []
        for link in variant.links[3:]:
            placement = data.oMi[model.getJointId(link.joint.name)]
            lines.append((placement.translation, placement.rotation @ np.array(link.joint.axis)))
        centre = lines[1][0]  # the pitch joint's origin: the wrist centre
        for point, axis in lines:
            offset = centre - point
            assert np.linalg.norm(offset - axis * (axis @ offset)) < 1e-12


# -- the helical transmission -----------------------------------------------------------


def _numeric_call(function, values):
    rng = np.random.default_rng(5)
    args = {}
    for i in range(function.n_in()):
        name = function.name_in(i)
        args[name] = values.get(name, rng.uniform(0.1, 1.0, function.size1_in(i)))
    return {k: np.array(v).ravel() for k, v in function.call(args).items()}, args


def test_helical_transmission_is_p_iv_eqs_12_to_14_and_55_to_57(derivation):
    """x = s/2 + u q, xdot_r = u qdot_r, and f_cr = tau_r / u: a torque step dtau moves the
    required piston force by exactly dtau / u (friction and the filter see the same step)."""
    variant = derivation.sog.variant
    for name in HELICAL:
        actuator = next(a for a in variant.actuators if a.name == name)
        kernel = next(k for k in derivation.subsystem(name).kernels if k.role == "control").function
        u, stroke = actuator.gear_ratio, actuator.cylinder.stroke
        defaults = {p.name: p.default for p in derivation.subsystem(name).params}
        fixed = {**defaults, "q": 0.7, "dq": 0.2, "dq_r": 0.5, "primed": 1.0, "p_s": 20e6, "p_t": 0.0,
                 "p_a": 8e6, "p_b": 6e6}  # fmt: skip
        base, args = _numeric_call(kernel, {**fixed, "tau_r": 800.0})
        moved, _ = _numeric_call(kernel, {**args, "tau_r": 1300.0})
        assert base["x"][0] == pytest.approx(stroke / 2 + u * 0.7, rel=1e-14)
        assert base["dx_r"][0] == pytest.approx(u * 0.5, rel=1e-14)
        assert moved["f_pr"][0] - base["f_pr"][0] == pytest.approx(500.0 / u, rel=1e-9)


def test_plant_helical_actuator_holds_the_wrist_against_gravity():
    """The plant maps piston force to torque through the same helix (tau = u f): started with
    the chamber pressures that balance Pinocchio's gravity torque, the wrist does not move."""
    pytest.importorskip("pinocchio")
    from vdc_compose.sim.plant import ArmPlant

    variant = load_variant(WRIST)
    plant = ArmPlant(variant)
    q0 = np.array([0.2, 0.4, -1.0, 0.5, 0.6, -0.4])
    state = plant.initial_state(q0)
    n = plant.n
    for actuator, (x, _, jac) in zip(variant.actuators, plant.piston_state(state)):
        if actuator.kind == "helical_rotary":
            q = q0[plant.joint_names.index(actuator.joint)]
            assert x == pytest.approx(actuator.cylinder.stroke / 2 + actuator.gear_ratio * q)
            assert jac == actuator.gear_ratio
    ddq = plant.derivatives(state, np.zeros(len(plant.actuators)))[n : 2 * n]
    assert np.abs(ddq[3:]).max() < 1e-6  # rad/s^2
    # and a chamber pressure step turns the joint the right way: +A dp u of torque
    k = next(i for i, a in enumerate(variant.actuators) if a.name == "wrist_roll_actuator")
    pushed = state.copy()
    pushed[2 * n + 4 * k] += 1.0e5
    assert plant.derivatives(pushed, np.zeros(len(plant.actuators)))[n + 3] > 1e-3


# -- the certificate ----------------------------------------------------------------------


def test_wrist_variant_is_proven_in_under_ten_seconds(derivation):
    certificate = prove(derivation)
    assert certificate.proven, certificate.failures
    assert certificate.seconds < 10.0  # issue 4
    ports = {c.cut.name: c for c in certificate.cuts if c.kind == "port"}
    for joint, actuator in zip(WRIST_JOINTS, HELICAL):
        assert ports[f"port_{joint}"].passed
        assert any(actuator in partner for partner in ports[f"port_{joint}"].partners)
    names = [r.name for r in certificate.identities]
    for actuator in HELICAL:
        assert any(n.startswith(f"{actuator}: transmission is power preserving") for n in names)
        assert any(n.startswith(f"{actuator}: valve inverse realises u_fd") for n in names)
    assert any("gripper" in n for n in names)


def test_refutes_helical_transmission_that_is_not_power_preserving(derivation):
    # torque to piston force as tau u instead of tau / u (the helix read the wrong way round)
    derivation = rewrite_output(derivation, "wrist_pitch_actuator", "control", "f_pr",
                   lambda o, s: o["f_pr"] + s["tau_r"] * (s["gear_ratio"] - 1 / s["gear_ratio"]))  # fmt: skip
    text = failures(prove(derivation))
    assert "wrist_pitch_actuator: transmission is power preserving, port[port_wrist_pitch]" in text
    assert "wrist_roll_actuator" not in text and "wrist_rotate_actuator" not in text


def test_refutes_helical_velocity_map_that_disagrees_with_the_force_map(derivation):
    # xdot_r = 2 u qdot_r with f_cr = tau_r / u: the port is no longer the piston power
    derivation = rewrite_output(derivation, "wrist_roll_actuator", "control", "dx_r", lambda o, s: 2 * o["dx_r"])
    assert "wrist_roll_actuator: transmission is power preserving, port[port_wrist_roll]" in failures(prove(derivation))


def test_helical_actuator_with_backlash_inverse_reuses_p_ii_law(derivation):
    """P-IV sec. 4.5 (eqs. 58-64): the shipped wrist has the backlash inverse of the rack and
    pinion on every helical joint, through the same reference kernel; still proven."""
    references = derivation.subsystem("references")
    names = [k.function.name() for k in references.kernels]
    for joint in WRIST_JOINTS:
        assert f"hiab033_wrist_references_{joint}_backlash" in names
    assert "hiab033_wrist_references_slew_backlash" not in names  # the arm's joints keep their law
    certificate = prove(derivation)
    assert certificate.proven, certificate.failures
    for joint in WRIST_JOINTS:
        assert any(f"backlash_{joint}" in r.name for r in certificate.identities)


# -- stack of the generated step (issue 6) --------------------------------------------------


def _worst_stack(folder: Path, build: Path) -> tuple[int, list[str]]:
    """Deepest call path of ``<prefix>_step`` from gcc's -fcallgraph-info=su (bytes)."""
    for source in folder.resolve().glob("*.c"):
        subprocess.run(["gcc", "-std=c99", "-O2", "-fcallgraph-info=su", "-c", str(source), "-o",
                        str(build / (source.stem + ".o"))], cwd=build, check=True)  # fmt: skip
    frame, calls = {}, {}
    node = re.compile(r'node: \{ title: "([^"]+)" label: "[^"]*\\n(\d+) bytes')
    edge = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    for ci in build.glob("*.ci"):
        text = ci.read_text()
        frame.update({name: int(size) for name, size in node.findall(text)})
        for source, target in edge.findall(text):
            calls.setdefault(source, []).append(target)

    def deepest(name, seen=()):
        if name in seen:
            raise AssertionError(f"recursion through {name}")
        best = (0, [])
        for callee in calls.get(name, []):
            best = max(best, deepest(callee, (*seen, name)))
        return frame.get(name, 0) + best[0], [name, *best[1]]

    return deepest(f"{folder.name}_step")


# slow: compiles the wrist with -fcallgraph-info (15 s); its manifest's figure is checked by
# tests/test_docs_figures.py in the default run
@pytest.mark.slow
def test_wrist_step_stack_fits_in_8_kib(wrist_generated, tmp_path):
    if shutil.which("gcc") is None:
        pytest.skip("gcc not installed")
    total, path = _worst_stack(wrist_generated, tmp_path)
    assert len(path) >= 2  # the step calls its kernels: the call graph was read
    assert total <= 8192, f"{total} bytes along {' -> '.join(path)}"


# -- closed loop --------------------------------------------------------------------------


def _wrist_ratios(result):
    return {j: result.metrics[f"ratio.vdc_over_baseline.{j}"] for j in WRIST_JOINTS}


@pytest.mark.parametrize("seed", [1, 4, 7])
def test_wrist_fixed_tip_short_run_beats_the_p_baseline(wrist_generated, seed):
    """The first 2.5 s of wrist_fixed_tip (the outward move up to full speed, gear gaps on the
    wrist), its VDC and P runs: VDC's error on every wrist joint is below the tuned P
    baseline's; the wrist valves peak at about 70 % (P-IV) and never saturate; every wrist
    gear opens its gap and loads its mesh (|theta_m - q| beyond half the 2.7 mrad gap). For
    three sensor-noise seeds (1: the file's): these hold whatever the noise draws, unlike the
    backlash inverse's effect (docs/results.md, P-IV)."""
    pytest.importorskip("pinocchio")
    from vdc_compose.scenario import load_scenario, shipped_scenarios
    from vdc_compose.sim.scenario_run import run_scenario

    scenario = load_scenario(shipped_scenarios()["wrist_fixed_tip"])
    assert [c if isinstance(c, str) else c.name for c in scenario.controllers] == ["vdc", "uncompensated", "baseline"]
    keep = [m for m in scenario.metrics if "uncompensated" not in str(m) and "theta_hat" not in str(m)]
    plant = scenario.plant.model_copy(update={"sensors": scenario.plant.sensors.model_copy(update={"seed": seed})})
    short = scenario.model_copy(update={"duration_s": 2.5, "controllers": scenario.controllers[::2], "plant": plant,
                                        "metrics": tuple(keep), "acceptance": ()})  # fmt: skip
    result = run_scenario(short, load_variant(WRIST), wrist_generated)
    ratios = _wrist_ratios(result)
    m = result.metrics
    assert all(np.isfinite(list(m.values())))
    assert all(r < 1.0 for r in ratios.values()), ratios
    assert 0.6 <= max(m["valve_peak.vdc.wrist_roll_actuator"], m["valve_peak.vdc.wrist_rotate_actuator"]) <= 0.8
    assert all(m[f"valve_saturation_s.vdc.{a}"] == 0 for a in HELICAL)
    deflection = result.series["gear_deflection"][1]  # theta_m - q [mrad], per run and gear
    for actuator in HELICAL:
        assert np.abs(deflection[f"vdc.{actuator}"][1]).max() > 1.35, actuator


def test_valve_peak_is_the_largest_command_magnitude():
    from vdc_compose.sim.closed_loop import Trace
    from vdc_compose.sim.metrics import of_run

    u = np.array([[0.1, -0.2], [-0.7, 0.3], [0.5, 0.05]])
    trace = Trace(np.arange(3) * 1e-3, np.zeros((3, 1)), np.zeros((3, 1)), u, np.zeros((3, 4)), np.zeros(3),
                  ["j"], ["a", "b"])  # fmt: skip
    assert of_run("valve_peak", "vdc", trace) == {"valve_peak.vdc.a": 0.7, "valve_peak.vdc.b": 0.3}


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["wrist_fixed_tip", "wrist_moving_tip"])
def test_wrist_scenarios_match_golden_and_half_the_baseline_error(tmp_path, scenario):
    """Issue 5 acceptance: rmse_deg.vdc < 0.5 x rmse_deg.baseline on every wrist joint, the
    file's acceptance (P-IV, issue 14) holds, and the run matches tests/golden/<scenario>
    (``simulate --check``) on the plant with the wrist gear gaps."""
    import json

    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "simulate", str(WRIST), "--scenario", scenario,
         "-o", str(tmp_path / "out"), "--check"],
        cwd=VARIANTS.parent, capture_output=True, text=True, timeout=1800,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    metrics = summary["metrics"]
    assert summary["accepted"] is True  # VDC below P, valve peaks, no wrist valve saturated
    for joint in WRIST_JOINTS:
        assert metrics[f"rmse_deg.vdc.{joint}"] < 0.5 * metrics[f"rmse_deg.baseline.{joint}"], joint
        assert metrics[f"rmse_deg.vdc.{joint}"] < 0.1, joint  # P-IV: the error does not grow with speed
    assert (tmp_path / "out" / "gear_deflection.png").is_file()


# -- 6-DOF pose reference (cartesian_pose) -------------------------------------------------

POSE_BLOCK = "reference: {kind: cartesian_pose, tcp_link: gripper, tcp_offset: [0.3, 0.0, 0.0]}"


@pytest.fixture(scope="module")
def pose_derivation(tmp_path_factory):
    text = WRIST.read_text().replace("include: modules/", f"include: {VARIANTS}/modules/")
    path = tmp_path_factory.mktemp("pose") / "hiab033_wrist.yaml"
    path.write_text(text.replace("reference: {kind: joint_space}", POSE_BLOCK))
    return derive_variant(path)


def _skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _expm(w):
    angle = np.linalg.norm(w)
    if angle < 1e-15:
        return np.eye(3)
    k = _skew(w / angle)
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _rpy(r):
    """Fixed-axis roll, pitch, yaw of ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    return np.array([np.arctan2(r[2, 1], r[2, 2]), -np.arcsin(r[2, 0]), np.arctan2(r[1, 0], r[0, 0])])


def _pose_call(derivation, given):
    f = next(k.function for k in derivation.subsystem("references").kernels if k.function.name().endswith("_pose"))
    owner = {link.joint.name: link.name for link in derivation.sog.variant.links}
    params = {(m.name, p.name): np.array(p.default) for m in derivation.subsystems for p in m.params}
    args = {}
    for i in range(f.n_in()):
        name = f.name_in(i)
        if name in given:
            args[name] = given[name]
        elif name.startswith(("origin_rotation_", "origin_translation_")):
            field = "origin_rotation" if name.startswith("origin_rotation_") else "origin_translation"
            args[name] = params[(owner[name[len(field) + 1 :]], field)]
        elif name in ("tool_rotation", "tool_translation"):
            args[name] = params[("gripper", "origin_" + name.split("_", 1)[1])]
        else:
            args[name] = params[("references", name)]
    return {k: np.array(v).ravel() for k, v in f.call(args).items()}


def _pinocchio_pose(variant, q):
    """TCP rotation, position and 6x6 Jacobian ([v; w] of the TCP point, base axes)."""
    import pinocchio as pin

    from vdc_compose.urdf import to_urdf

    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    frame = model.getFrameId("gripper")
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    placement = data.oMf[frame]
    offset = placement.rotation @ np.array([0.3, 0.0, 0.0])
    jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    jac_tcp = np.vstack([jac[:3] - _skew(offset) @ jac[3:], jac[3:]])
    return placement.rotation.copy(), placement.translation + offset, jac_tcp  # copies: Pinocchio reuses data


def _random_pose_state(rng):
    # wrist_pitch away from 0, where the roll and rotate axes line up (singular)
    return np.array([rng.uniform(-1, 1), rng.uniform(0.1, 0.8), rng.uniform(-1.6, -0.8),
                     rng.uniform(-2, 2), rng.uniform(0.4, 1.2) * rng.choice([-1, 1]), rng.uniform(-2, 2)])  # fmt: skip


def test_pose_law_zero_error_gives_the_feedforward_through_the_true_jacobian(pose_derivation):
    """At x_d = x and R_d = R (Pinocchio's forward kinematics): e_o = 0 and J qdot_r =
    [xdot_d; w_d] with J the Jacobian of the TCP from Pinocchio (independent)."""
    pytest.importorskip("pinocchio")
    variant = pose_derivation.sog.variant
    rng = np.random.default_rng(21)
    for _ in range(20):
        q = _random_pose_state(rng)
        rotation, position, jac = _pinocchio_pose(variant, q)
        dx_d, w_d = rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.5, 0.5, 3)
        out = _pose_call(pose_derivation, {"q": q, "dq": rng.uniform(-1, 1, 6), "x_d": position, "dx_d": dx_d,
                                           "ddx_d": np.zeros(3), "rpy_d": _rpy(rotation), "w_d": w_d,
                                           "dw_d": np.zeros(3)})  # fmt: skip
        assert np.allclose(out["tcp_position"], position, atol=1e-12)
        assert np.abs(out["orientation_error"]).max() < 1e-12
        assert out["singular"][0] == 0
        assert np.allclose(jac @ out["dq_r"], np.concatenate([dx_d, w_d]), atol=1e-9)


def test_pose_law_orientation_feedback_turns_towards_the_desired_attitude(pose_derivation):
    """R_d = exp(delta x) R: e_o = delta to first order, and the required angular velocity
    J_w qdot_r = Lambda_o e_o points along delta (position error zero)."""
    pytest.importorskip("pinocchio")
    variant = pose_derivation.sog.variant
    gain = variant.reference.orientation_gain
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = _random_pose_state(rng)
        rotation, position, jac = _pinocchio_pose(variant, q)
        delta = rng.normal(size=3) * 1e-4
        zero = np.zeros(3)
        out = _pose_call(pose_derivation, {"q": q, "dq": zero.repeat(2), "x_d": position, "dx_d": zero,
                                           "ddx_d": zero, "rpy_d": _rpy(_expm(delta) @ rotation), "w_d": zero,
                                           "dw_d": zero})  # fmt: skip
        assert np.allclose(out["orientation_error"], delta, rtol=0, atol=1e-7)
        twist = jac @ out["dq_r"]
        assert np.allclose(twist[:3], 0, atol=1e-9)
        assert np.allclose(twist[3:], gain * out["orientation_error"], atol=1e-9)
        assert twist[3:] @ delta > 0


def _pose_at(derivation, state, t):
    q, dq, x_d, dx_d, ddx_d, r_d, w_d, dw_d = state
    return _pose_call(derivation, {
        "q": q + dq * t, "dq": dq, "x_d": x_d + dx_d * t + 0.5 * ddx_d * t**2, "dx_d": dx_d + ddx_d * t,
        "ddx_d": ddx_d, "rpy_d": _rpy(_expm(w_d * t + 0.5 * dw_d * t**2) @ r_d), "w_d": w_d + dw_d * t,
        "dw_d": dw_d})  # fmt: skip


def test_pose_law_analytic_derivative_matches_finite_differences(pose_derivation):
    """ddq_r (CasADi jtimes, dR_d/dt = (w_d x) R_d) against a central difference of qdot_r
    along q + dq t, x_d(t), R_d(t) = exp((w_d t + dw_d t^2 / 2) x) R_d, w_d + dw_d t."""
    rng = np.random.default_rng(8)
    for _ in range(10):
        q, dq = _random_pose_state(rng), rng.uniform(-0.5, 0.5, 6)
        x_d, dx_d, ddx_d = rng.uniform(1.5, 2.5, 3), rng.uniform(-0.3, 0.3, 3), rng.uniform(-1, 1, 3)
        r_d = _expm(rng.normal(size=3))
        w_d, dw_d = rng.uniform(-0.5, 0.5, 3), rng.uniform(-1, 1, 3)

        state = (q, dq, x_d, dx_d, ddx_d, r_d, w_d, dw_d)
        h = 1e-5
        numeric = (_pose_at(pose_derivation, state, h)["dq_r"] - _pose_at(pose_derivation, state, -h)["dq_r"]) / (2 * h)
        analytic = _pose_at(pose_derivation, state, 0.0)["ddq_r"]
        assert np.allclose(analytic, numeric, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(numeric).max()))


def test_pose_law_at_the_wrist_singularity_is_finite_and_flagged(pose_derivation):
    """wrist_pitch = 0 lines the roll and rotate axes up: det J = 0, the damped inverse keeps
    qdot_r finite and the status bit (denominator) is raised."""
    q = np.array([0.2, 0.4, -1.1, 0.5, 0.0, -0.3])
    zero = np.zeros(3)
    out = _pose_call(pose_derivation, {"q": q, "dq": np.zeros(6), "x_d": np.array([2.0, 0.5, 1.0]), "dx_d": zero,
                                       "ddx_d": zero, "rpy_d": np.array([0.1, 0.2, 0.3]), "w_d": zero,
                                       "dw_d": zero})  # fmt: skip
    assert out["singular"][0] == 1
    assert np.all(np.isfinite(out["dq_r"])) and np.all(np.isfinite(out["ddq_r"]))
    away = _pose_call(pose_derivation, {"q": q + np.array([0, 0, 0, 0, 0.6, 0]), "dq": np.zeros(6),
                                        "x_d": np.array([2.0, 0.5, 1.0]), "dx_d": zero, "ddx_d": zero,
                                        "rpy_d": np.array([0.1, 0.2, 0.3]), "w_d": zero, "dw_d": zero})  # fmt: skip
    assert away["singular"][0] == 0


def test_pose_variant_is_proven_and_composes(pose_derivation):
    certificate = prove(pose_derivation)
    assert certificate.proven, certificate.failures
    names = {s.name for s in pose_derivation.references}
    assert {"rpy_d.tcp.roll", "w_d.tcp.z", "dw_d.tcp.x", "x_d.tcp.y"} <= names
    assert not any(n.startswith("q_d.") for n in names)  # all six joints follow the pose


def test_pose_reference_needs_six_joints(tmp_path):
    from vdc_compose.variant.loader import VariantError

    text = (VARIANTS / "hiab033_arm.yaml").read_text().replace("include: modules/", f"include: {VARIANTS}/modules/")
    path = tmp_path / "arm_pose.yaml"
    path.write_text(text + "reference: {kind: cartesian_pose, tcp_link: tilt_boom}\n")
    with pytest.raises(VariantError) as info:
        derive_variant(path)
    assert info.value.field_path == "reference.tcp_link"
    assert "exactly 6 actuated joints" in info.value.message
    assert info.value.location.line == text.count("\n") + 1


@pytest.fixture(scope="module")
def pose_generated(tmp_path_factory):
    """The wrist variant with the 6-DOF pose reference, composed: (variant file, folder)."""
    folder = tmp_path_factory.mktemp("pose_c")
    text = WRIST.read_text().replace("include: modules/", f"include: {VARIANTS}/modules/")
    path = folder / "hiab033_wrist.yaml"
    path.write_text(text.replace("reference: {kind: joint_space}", POSE_BLOCK))
    return path, compose(path, folder / "out").target


def test_pose_controller_compiles_and_flags_the_singularity_in_c(pose_generated):
    """The generated C of the pose law (gathers of x_d, rpy_d, w_d, dw_d, the 6x6 solve): at
    wrist_pitch = 0 the step raises the denominator bit and stays finite; away from it not."""
    from vdc_compose import Controller

    path, target = pose_generated
    controller = Controller(target)
    variant = load_variant(path)
    joints = [link.joint.name for link in variant.links]
    sensors = {"p_s": 20.0e6, "p_t": 0.0}
    sensors.update({f"p_{s}.{a.name}": 6.0e6 for a in variant.actuators for s in "ab"})

    def step(q):
        signals = dict(sensors)
        signals.update({f"q.{j}": v for j, v in zip(joints, q)})
        signals.update({f"dq.{j}": 0.0 for j in joints})
        references = {f"{k}.tcp.{a}": 0.0 for k in ("dx_d", "ddx_d", "w_d", "dw_d") for a in "xyz"}
        references.update({"x_d.tcp.x": 2.0, "x_d.tcp.y": 0.5, "x_d.tcp.z": 1.0})
        references.update({"rpy_d.tcp.roll": 0.1, "rpy_d.tcp.pitch": 0.2, "rpy_d.tcp.yaw": 0.3})
        return controller.step(signals, references)

    singular = step([0.2, 0.4, -1.1, 0.5, 0.0, -0.3])
    assert "denominator" in controller.status_names(singular["status"])
    assert all(np.isfinite(v) for k, v in singular.items() if k != "status")
    regular = step([0.2, 0.4, -1.1, 0.5, 0.6, -0.3])
    assert "denominator" not in controller.status_names(regular["status"])
    assert all(-1.0 <= regular[f"u.{a.name}"] <= 1.0 for a in variant.actuators)


def test_pose_law_closes_the_loop_on_the_plant(pose_generated):
    """Closed loop (generated C, Pinocchio plant, sensors): the tool turns 20 deg about the
    base z axis in 2 s (quintic) with its TCP held; measured 3.9 mm / 0.18 deg at worst,
    0.009 deg at the end. Bounds 10 mm, 0.5 deg, 0.05 deg."""
    pin = pytest.importorskip("pinocchio")
    from vdc_compose import Controller
    from vdc_compose.sim.plant import ArmPlant
    from vdc_compose.sim.sensors import SensorModel, SensorOptions
    from vdc_compose.sim.trajectories import PointToPoint
    from vdc_compose.urdf import to_urdf

    path, target = pose_generated
    variant = load_variant(path)
    controller = Controller(target)
    assert controller.reset() == 0
    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    frame = model.getFrameId("gripper")

    def pose(q):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        placement = data.oMf[frame]
        return placement.rotation.copy(), placement.translation + placement.rotation @ np.array([0.3, 0.0, 0.0])

    q0 = np.array([0.0, 0.3, -1.2, 0.3, 0.7, -0.2])
    rotation0, x0 = pose(q0)
    axis, move = np.array([0.0, 0.0, 1.0]), PointToPoint.through([np.zeros(1), np.radians([20.0])], [(0.5, 2.5)])
    plant = ArmPlant(variant)
    state, n, period = plant.initial_state(q0), 6, 1.0e-3
    sensors = SensorModel(
        ["revolute"] * n, n, period, SensorOptions(), 1, q0, state[2 * n :].reshape(n, 4)[:, :2].ravel()
    )
    joints, actuators = [link.joint.name for link in variant.links], [a.name for a in variant.actuators]
    position_error, angle_error = [], []
    for k in range(3500):
        s, ds, dds = move(k * period)
        desired = _expm(axis * s[0]) @ rotation0
        q, dq = state[:n], state[n : 2 * n]
        q_m, dq_m, p_m = sensors.measure(q, dq, state[2 * n :].reshape(n, 4)[:, :2].ravel())
        signals = {"p_s": 20.0e6, "p_t": 0.0}
        signals.update({f"q.{j}": v for j, v in zip(joints, q_m)})
        signals.update({f"dq.{j}": v for j, v in zip(joints, dq_m)})
        signals.update(
            {f"p_{side}.{a}": p_m[2 * i + c] for i, a in enumerate(actuators) for c, side in enumerate("ab")}
        )
        references = {}
        for i, a in enumerate("xyz"):
            references.update({f"x_d.tcp.{a}": x0[i], f"dx_d.tcp.{a}": 0.0, f"ddx_d.tcp.{a}": 0.0,
                               f"w_d.tcp.{a}": axis[i] * ds[0], f"dw_d.tcp.{a}": axis[i] * dds[0]})  # fmt: skip
        references.update({f"rpy_d.tcp.{a}": v for a, v in zip(("roll", "pitch", "yaw"), _rpy(desired))})
        out = controller.step(signals, references)
        assert out["status"] == 0
        rotation, x = pose(q)
        position_error.append(np.linalg.norm(x - x0))
        angle_error.append(np.degrees(np.arccos(np.clip((np.trace(desired @ rotation.T) - 1) / 2, -1, 1))))
        state = plant.step(state, np.array([out[f"u.{a}"] for a in actuators]), period)
    assert max(position_error) < 0.010
    assert max(angle_error) < 0.5
    assert angle_error[-1] < 0.05
