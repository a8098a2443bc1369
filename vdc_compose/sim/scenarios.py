"""Scenarios: the generated VDC controller and a baseline side by side on one plant.

Each scenario returns named runs (traces) and metrics ``{name: value}`` as documented in
the README. Metrics compare runs of the same reference on the same plant.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vdc_compose.sim.backlash_cycles import backlash_reference  # noqa: F401 (moved; benchmarks)
from vdc_compose.sim.closed_loop import ProportionalController, Trace, VdcLoopController, run
from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS  # noqa: F401 (tests/test_compiled_plant.py)
from vdc_compose.sim.plant import ArmPlant, PlantOptions
from vdc_compose.sim.trajectories import PointToPoint
from vdc_compose.variant.format import Variant

# Plant parameters off by 0.9-1.1x against the controller's model (the robustness tests
# of the XS 031 study, HYDRAULIC_CRANE_PARAMETERS.md): heavier, less friction, a faster
# valve, a softer oil.
MISMATCH = PlantOptions(mass_scale=1.1, friction_scale=0.9, valve_scale=1.05, bulk_modulus_scale=0.95)

# Which implementation of the plant the scenarios integrate: "compiled" (the same
# equations as C, sim/compiled_plant.py; falls back to Python for a variant it cannot
# compile), "python", or "auto" (compiled for the arm and the platform, Python for the
# gear gap; the reasons in compiled_plant.PLANTS). Set by ``vdc-compose simulate --plant``.
PLANT_KIND: ContextVar[str] = ContextVar("plant_kind", default="auto")


def arm_plant(variant: Variant, options: PlantOptions, model: str = "arm", **fields) -> ArmPlant:
    """The scenarios' plant ``model`` (arm, platform, gear_backlash), compiled or Python by ``PLANT_KIND``."""
    from vdc_compose.sim.compiled_plant import make_arm_plant

    return make_arm_plant(variant, options, PLANT_KIND.get(), model, **fields)


@dataclass
class ScenarioResult:
    scenario: str
    variant: str
    runs: dict[str, Trace] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    acceptance: dict[str, bool] = field(default_factory=dict)  # expression -> holds (scenario files)
    # extra plots: file stem -> (y label, {run: (time, values)})
    series: dict[str, tuple[str, dict[str, tuple[np.ndarray, np.ndarray]]]] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    name: str
    variant: str  # the variant it is written for
    description: str
    run: Callable[..., ScenarioResult]
    # Further controllers the scenario compares against: name -> the variant to compose from
    # the scenario's own; ``pipeline.run_scenario`` composes them and passes ``companions``.
    companions: Mapping[str, Callable[[Variant], Variant]] = field(default_factory=dict)


def rmse_deg(trace: Trace) -> np.ndarray:
    error = trace.q_d - trace.q
    return np.degrees(np.sqrt(np.mean(error**2, axis=0)))


def _vdc(generated: Path, variant: Variant, adapt: bool, real: str = "double"):
    from vdc_compose import Controller

    controller = Controller(generated, real=real)
    if adapt:
        for p in controller.manifest["parameters"]:
            if p["field"].endswith("_adapt"):
                controller.set_param(p["name"], 1.0)
    if controller.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    hyd = variant.hydraulics
    return VdcLoopController(controller, [link.joint.name for link in variant.links],
                             [a.name for a in variant.actuators], hyd.supply_pressure, hyd.tank_pressure)  # fmt: skip


def arm_tracking(generated: Path, variant: Variant, progress=None, duration: float = 9.0) -> ScenarioResult:
    """Multi-joint quintic moves out and back; VDC vs joint P control, plus VDC on a plant
    off by 0.9-1.1x with adaptation on and off."""
    q0 = np.array([0.0, 0.3, -1.2])
    q1 = np.array([0.4, 0.7, -0.7])
    reference = PointToPoint.through([q0, q1, q0], [(1.0, 4.0), (5.0, 8.0)])
    joints = [link.joint.name for link in variant.links]
    actuator_joint = [joints.index(a.joint) for a in variant.actuators]
    # Baseline gains: the best of a sweep of k_p in {2, 4, 5, 6, 8, 10, 12, 15, 20, 40} per
    # joint on the nominal plant (lowest RMSE without a limit cycle at rest).
    baseline = ProportionalController([5.0, 10.0, 12.0], actuator_joint)
    nominal = PlantOptions()
    runs = {
        "vdc": (arm_plant(variant, nominal), _vdc(generated, variant, adapt=False)),
        "baseline": (arm_plant(variant, nominal), baseline),
        "vdc_mismatch": (arm_plant(variant, MISMATCH), _vdc(generated, variant, adapt=False)),
        "vdc_mismatch_adapt": (arm_plant(variant, MISMATCH), _vdc(generated, variant, adapt=True)),
    }
    result = ScenarioResult("arm_tracking", variant.name)
    for i, (name, (plant, controller)) in enumerate(runs.items()):
        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(runs) * duration))

        result.runs[name] = run(plant, controller, reference, duration, q0, seed=1 + i, progress=report)
    for name, trace in result.runs.items():
        for joint, value in zip(joints, rmse_deg(trace)):
            result.metrics[f"rmse_deg.{name}.{joint}"] = float(value)
    for joint in joints:
        ratio = result.metrics[f"rmse_deg.vdc.{joint}"] / result.metrics[f"rmse_deg.baseline.{joint}"]
        result.metrics[f"ratio.vdc_over_baseline.{joint}"] = float(ratio)
    return result


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("arm_tracking", "hiab033_arm", arm_tracking.__doc__.split("\n")[0], arm_tracking),
    )
}


def floating_base_waves(generated: Path, variant: Variant, progress=None, duration: float = 10.0) -> ScenarioResult:
    """Platform roll, pitch and heave (3 deg at 0.3 Hz, 2 deg at 0.2 Hz, 5 cm at 0.5 Hz),
    TCP held in the inertial frame; baseline = the same controller told the base is still."""
    from vdc_compose.sim.platform import PlatformMotion
    from vdc_compose.sim.sensors import SensorModel, SensorOptions

    q0 = np.array([0.0, 0.3, -1.2])
    motion = PlatformMotion()
    reference = variant.reference
    result = ScenarioResult("floating_base_waves", variant.name)
    runs = {"compensated": True, "baseline": False}
    for i, (name, compensate) in enumerate(runs.items()):
        plant = arm_plant(variant, PlantOptions(), "platform", motion=motion)
        loop = _vdc(generated, variant, adapt=False)
        state = plant.initial_state(q0)
        n, m = plant.n, len(plant.actuators)
        x_hold = plant.tcp_inertial(q0, 0.0, reference.tcp_link, reference.tcp_offset)
        period = 1.0 / variant.control.rate_hz
        sensors = SensorModel([l.joint.type for l in variant.links], m, period, SensorOptions(), 1 + i, q0,
                              state[2 * n :].reshape(m, 4)[:, :2].ravel())  # fmt: skip
        times, qs, errors, commands = [], [], [], []
        for k in range(int(round(duration / period))):
            t = k * period
            q, dq = state[:n], state[n : 2 * n]
            pressures = state[2 * n :].reshape(m, 4)[:, :2].ravel()
            q_m, dq_m, p_m = sensors.measure(q, dq, pressures)
            twist, twist_rate = plant.base_twist(t)
            pose = motion.pose(t)
            signals = {"p_s": loop.supply, "p_t": loop.tank}
            for j, joint in enumerate(loop.joints):
                signals[f"q.{joint}"], signals[f"dq.{joint}"] = q_m[j], dq_m[j]
            for a, actuator in enumerate(loop.actuators):
                signals[f"p_a.{actuator}"], signals[f"p_b.{actuator}"] = p_m[2 * a], p_m[2 * a + 1]
            for axis, v, dv in zip(("vx", "vy", "vz", "wx", "wy", "wz"), twist, twist_rate):
                signals[f"v_base.{axis}"] = v if compensate else 0.0
                signals[f"dv_base.{axis}"] = dv if compensate else 0.0
            for axis, p in zip(("x", "y", "z", "roll", "pitch", "yaw"), pose):
                signals[f"pose_base.{axis}"] = p if compensate else 0.0
            refs = {}
            for c, axis in enumerate("xyz"):
                refs.update({f"x_d.tcp.{axis}": x_hold[c], f"dx_d.tcp.{axis}": 0.0, f"ddx_d.tcp.{axis}": 0.0})
            out = loop.controller.step(signals, refs)
            command = np.array([out[f"u.{a}"] for a in loop.actuators])
            times.append(t)
            qs.append(q.copy())
            errors.append(plant.tcp_inertial(q, t, reference.tcp_link, reference.tcp_offset) - x_hold)
            commands.append(command)
            state = plant.step(state, command, period)
            if not np.all(np.isfinite(state)):
                raise FloatingPointError(f"the plant state became non-finite at t = {t:.3f} s")
            if progress and k % 100 == 0:
                progress((i * duration + t) / (len(runs) * duration))
        errors = np.array(errors)
        trace = Trace(np.array(times), np.array(qs), np.tile(q0, (len(times), 1)), np.array(commands),
                      np.zeros((len(times), 2 * m)), np.zeros(len(times)), plant.joint_names,
                      [a.name for a in plant.actuators])  # fmt: skip
        result.runs[name] = trace
        norm_mm = 1e3 * np.sqrt(np.sum(errors**2, axis=1))
        result.series.setdefault("tcp_error", ("TCP position error, inertial frame [mm]", {}))[1][name] = (
            trace.time, norm_mm)
        result.metrics[f"tcp_error_rms_mm.{name}"] = float(1e3 * np.sqrt(np.mean(np.sum(errors**2, axis=1))))
        result.metrics[f"tcp_error_max_mm.{name}"] = float(1e3 * np.sqrt(np.sum(errors**2, axis=1)).max())
    result.metrics["ratio.compensated_over_baseline"] = (
        result.metrics["tcp_error_rms_mm.compensated"] / result.metrics["tcp_error_rms_mm.baseline"]
    )
    return result


SCENARIOS["floating_base_waves"] = Scenario(
    "floating_base_waves", "hiab033_floating", floating_base_waves.__doc__.split("\n")[0], floating_base_waves
)


def _hanging_state(variant: Variant, q_arm) -> np.ndarray:
    """Arm joints ``q_arm`` with the passive joints at their hanging rest (sway_1 levels the
    chain against the boom plane angle, sway_2 = 0), found by Newton on Pinocchio's gravity."""
    import pinocchio as pin

    from vdc_compose.urdf import to_urdf

    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    passive = [i for i, link in enumerate(variant.links) if link.joint.passive]
    active = [i for i, link in enumerate(variant.links) if not link.joint.passive]
    index = [model.joints[model.getJointId(link.joint.name)].idx_q for link in variant.links]
    q = np.zeros(len(variant.links))
    q[active] = q_arm
    for _ in range(30 if passive else 0):
        qq = np.zeros(model.nq)
        qq[index] = q
        g = pin.computeGeneralizedGravity(model, data, qq)[index][passive]
        if np.max(np.abs(g)) < 1e-10:
            break
        jac = pin.computeGeneralizedGravityDerivatives(model, data, qq)[np.ix_(index, index)][np.ix_(passive, passive)]
        q[passive] -= np.linalg.solve(jac, g)
    return q


def _tcp_positions(variant: Variant, qs: np.ndarray) -> np.ndarray:
    """Centre of mass of gripper + payload (the TCP) along a trace, from Pinocchio."""
    import pinocchio as pin

    from vdc_compose.urdf import to_urdf

    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    frame = model.getFrameId(variant.reference.tcp_link)
    index = [model.joints[model.getJointId(link.joint.name)].idx_q for link in variant.links]
    offset = np.array(variant.reference.tcp_offset)
    out = np.zeros((len(qs), 3))
    for k, q in enumerate(qs):
        qq = np.zeros(model.nq)
        qq[index] = q
        pin.forwardKinematics(model, data, qq)
        pin.updateFramePlacements(model, data)
        out[k] = data.oMf[frame].act(offset)
    return out


def _start_pose(variant: Variant, reach: float, height: float) -> np.ndarray:
    """Hanging rest with the TCP at (reach, 0, height): slew 0, telescope 0.3 m, lift and
    tilt by Newton's method on the TCP position (finite-difference Jacobian)."""
    q_arm = np.array([0.0, 0.8, -1.7, 0.3])
    for _ in range(40):
        q = _hanging_state(variant, q_arm)
        residual = _tcp_positions(variant, q[None, :])[0][[0, 2]] - np.array([reach, height])
        if np.max(np.abs(residual)) < 1e-10:
            break
        jac = np.zeros((2, 2))
        for k, i in enumerate((1, 2)):
            step = q_arm.copy()
            step[i] += 1e-7
            moved = _tcp_positions(variant, _hanging_state(variant, step)[None, :])[0][[0, 2]]
            jac[:, k] = (moved - residual - np.array([reach, height])) / 1e-7
        q_arm[[1, 2]] -= np.linalg.solve(jac, residual)
    return _hanging_state(variant, q_arm)


def settling_time(time: np.ndarray, value: np.ndarray, final: float, band: float, start: float) -> float:
    """Time from ``start`` after which ``value`` stays within ``final +- band``."""
    outside = np.flatnonzero(np.abs(value - final) > band)
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == len(time) - 1:
        return math.inf
    return float(time[last + 1] - start)


def anti_sway(generated: Path, variant: Variant, progress=None, ramp: float = 1.8,
              duration: float = 24.0) -> ScenarioResult:  # fmt: skip
    """Gripper centre of mass driven 0.4 m outwards by a quintic ramp, held (P-I); anti-sway
    vs the same controller blind to the sway (sway gain = TCP gain, i.e. boom-tip control)."""
    from vdc_compose.sim.sensors import SensorModel, SensorOptions

    # P-I moves its gripper from 2.4 m to 2.8 m in its crane's coordinates; our arm model
    # reaches 3.4 m at this height with lift and tilt inside their limits. Same 0.4 m stroke.
    start_x, stroke, height, t0 = 3.4, 0.4, -0.3, 1.0
    reference = variant.reference
    q0 = _start_pose(variant, start_x, height)
    x0 = _tcp_positions(variant, q0[None, :])[0]
    goal = x0 + np.array([stroke, 0.0, 0.0])
    move = PointToPoint.through([x0, goal], [(t0, t0 + ramp)])
    passive = [i for i, link in enumerate(variant.links) if link.joint.passive]
    runs = {"anti_sway": reference.sway_gain, "baseline": reference.gain}
    result = ScenarioResult(f"anti_sway_{str(ramp).replace('.', '_')}s", variant.name)
    period = 1.0 / variant.control.rate_hz
    for i, (name, sway_gain) in enumerate(runs.items()):
        plant = arm_plant(variant, PlantOptions())
        loop = _vdc(generated, variant, adapt=False)
        if passive:
            loop.controller.set_param("references.tcp_sway_gain", sway_gain)
        if loop.controller.reset() != 0:
            raise RuntimeError("the generated controller refused its parameters")
        state = plant.initial_state(q0)
        n, m = plant.n, len(plant.actuators)
        sensors = SensorModel([link.joint.type for link in variant.links], m, period, SensorOptions(), 1 + i, q0,
                              state[2 * n :].reshape(m, 4)[:, :2].ravel())  # fmt: skip
        times, qs, commands, statuses = [], [], [], []
        for k in range(int(round(duration / period))):
            t = k * period
            q, dq = state[:n], state[n : 2 * n]
            pressures = state[2 * n :].reshape(m, 4)[:, :2].ravel()
            q_m, dq_m, p_m = sensors.measure(q, dq, pressures)
            signals = {"p_s": loop.supply, "p_t": loop.tank}
            for j, joint in enumerate(loop.joints):
                signals[f"q.{joint}"], signals[f"dq.{joint}"] = q_m[j], dq_m[j]
            for a, actuator in enumerate(loop.actuators):
                signals[f"p_a.{actuator}"], signals[f"p_b.{actuator}"] = p_m[2 * a], p_m[2 * a + 1]
            x_d, dx_d, ddx_d = move(t)
            refs = {}
            for c, axis in enumerate("xyz"):
                refs.update({f"x_d.tcp.{axis}": x_d[c], f"dx_d.tcp.{axis}": dx_d[c], f"ddx_d.tcp.{axis}": ddx_d[c]})
            out = loop.controller.step(signals, refs)
            command = np.array([out[f"u.{a}"] for a in loop.actuators])
            times.append(t)
            qs.append(q.copy())
            commands.append(command)
            statuses.append(out["status"])
            state = plant.step(state, command, period)
            if not np.all(np.isfinite(state)):
                raise FloatingPointError(f"the plant state became non-finite at t = {t:.3f} s")
            if progress and k % 100 == 0:
                progress((i * duration + t) / (len(runs) * duration))
        qs, times = np.array(qs), np.array(times)
        tcp = _tcp_positions(variant, qs)
        desired = np.array([move(t)[0] for t in times])
        trace = Trace(times, qs, np.tile(q0, (len(times), 1)), np.array(commands), np.zeros((len(times), 2 * m)),
                      np.array(statuses), plant.joint_names, [a.name for a in plant.actuators])  # fmt: skip
        result.runs[name] = trace
        result.series.setdefault("gripper_reach", ("gripper centre of mass, reach x [m]", {}))[1][name] = (
            times, tcp[:, 0])
        result.series.setdefault("sway", ("sway angles [deg]", {}))[1].update(
            {f"{name}.{variant.links[j].joint.name}": (times, np.degrees(qs[:, j] - q0[j])) for j in passive})
        result.series["gripper_reach"][1]["reference"] = (times, desired[:, 0])
        band = 0.02 * stroke
        result.metrics[f"settling_time_s.{name}"] = settling_time(times, tcp[:, 0], goal[0], band, t0)
        result.metrics[f"overshoot_m.{name}"] = float(max(tcp[:, 0].max() - goal[0], 0.0))
        if passive:
            result.metrics[f"sway_peak_deg.{name}"] = float(np.degrees(np.abs(qs[:, passive] - q0[passive]).max()))
    # A run that never enters its band for good has settling time null; the speedup is then
    # a lower bound, taken with the time the run had (duration - t0), and flagged.
    anti, base = result.metrics["settling_time_s.anti_sway"], result.metrics["settling_time_s.baseline"]
    bound = not math.isfinite(base)
    result.metrics["speedup"] = ((duration - t0) if bound else base) / anti if math.isfinite(anti) else 0.0
    result.metrics["speedup_is_lower_bound"] = 1.0 if bound else 0.0
    if bound:
        result.notes.append(f"the baseline did not settle within {duration - t0:g} s; speedup is a lower bound")
    result.notes.append(f"2 % band = {0.02 * stroke * 1e3:.0f} mm around the goal; settling time counted from the "
                        f"start of the ramp at t = {t0:g} s")  # fmt: skip
    return result


def _anti_sway_1_8s(generated, variant, progress=None):
    return anti_sway(generated, variant, progress, ramp=1.8)


def _anti_sway_1_6s(generated, variant, progress=None):
    return anti_sway(generated, variant, progress, ramp=1.6)


for _name, _fn, _ramp in (("anti_sway_1_8s", _anti_sway_1_8s, 1.8), ("anti_sway_1_6s", _anti_sway_1_6s, 1.6)):
    SCENARIOS[_name] = Scenario(_name, "hiab033_grapple",
                                f"gripper 0.4 m outwards in {_ramp} s, anti-sway vs sway-blind (P-I)", _fn)  # fmt: skip


# -- spherical wrist (P-IV) -------------------------------------------------------------

# Wrist-joint baseline gains: the best of a sweep of k_p in {1, 2, 3, 4, 6, 8, 10, 12, 15, 20}
# per wrist joint on the nominal plant, wrist_fixed_tip (lowest RMSE without a limit cycle at
# rest; pitch oscillates from 10, roll and rotate from 20; table in the README); the arm
# keeps arm_tracking's gains.
WRIST_BASELINE_GAINS = (5.0, 10.0, 12.0, 15.0, 8.0, 15.0)


def _wrist_reference(peak_deg_s, arm_target, hold: float = 1.0, move: float = 3.0, rest: float = 1.0):
    """Quintic out and back: each wrist joint peaks at ``peak_deg_s`` (a quintic's peak
    speed is 1.875 x its mean), the arm moves to ``arm_target`` and back at the same times."""
    q0 = np.array([0.0, 0.3, -1.2, 0.0, 0.0, 0.0])
    stroke = np.radians(np.asarray(peak_deg_s, dtype=float)) * move / 1.875
    q1 = np.concatenate([arm_target, stroke])
    times = [(hold, hold + move), (hold + move + rest, hold + 2 * move + rest)]
    return q0, PointToPoint.through([q0, q1, q0], times), hold + 2 * move + 2 * rest


def wrist_tracking(generated: Path, variant: Variant, name: str, peak_deg_s, arm_target, progress=None,
                   duration: float | None = None, baseline_gains=WRIST_BASELINE_GAINS) -> ScenarioResult:  # fmt: skip
    """VDC against joint P control on one plant and one reference (P-IV sec. 6)."""
    q0, reference, full = _wrist_reference(peak_deg_s, np.asarray(arm_target, dtype=float))
    duration = full if duration is None else duration
    joints = [link.joint.name for link in variant.links]
    actuator_joint = [joints.index(a.joint) for a in variant.actuators]
    runs = {
        "vdc": _vdc(generated, variant, adapt=False),
        "baseline": ProportionalController(list(baseline_gains), actuator_joint),
    }
    result = ScenarioResult(name, variant.name)
    for i, (run_name, controller) in enumerate(runs.items()):
        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(runs) * duration))

        plant = arm_plant(variant, PlantOptions())
        result.runs[run_name] = run(plant, controller, reference, duration, q0, seed=1 + i, progress=report)
    for run_name, trace in result.runs.items():
        for joint, value in zip(joints, rmse_deg(trace)):
            result.metrics[f"rmse_deg.{run_name}.{joint}"] = float(value)
    for joint in joints:
        ratio = result.metrics[f"rmse_deg.vdc.{joint}"] / result.metrics[f"rmse_deg.baseline.{joint}"]
        result.metrics[f"ratio.vdc_over_baseline.{joint}"] = float(ratio)
    wrist = [joints[j] for a, j in zip(variant.actuators, actuator_joint) if a.kind == "helical_rotary"]
    result.metrics["ratio.vdc_over_baseline.worst_wrist"] = max(
        result.metrics[f"ratio.vdc_over_baseline.{j}"] for j in wrist)
    result.notes.append(f"wrist peak speeds {', '.join(f'{v:g}' for v in peak_deg_s)} deg/s; "
                        f"baseline k_p {', '.join(f'{g:g}' for g in baseline_gains)}")  # fmt: skip
    return result


def wrist_fixed_tip(generated: Path, variant: Variant, progress=None, duration: float | None = None) -> ScenarioResult:
    """Quintic wrist orientation moves at up to 60, 20, 60 deg/s with the arm tip held (P-IV Fig. 5)."""
    return wrist_tracking(generated, variant, "wrist_fixed_tip", (60.0, 20.0, 60.0), (0.0, 0.3, -1.2),
                          progress, duration)  # fmt: skip


def wrist_moving_tip(generated: Path, variant: Variant, progress=None, duration: float | None = None) -> ScenarioResult:
    """Quintic wrist moves at up to 40, 20, 30 deg/s while the arm moves as in arm_tracking (P-IV Fig. 6)."""
    return wrist_tracking(generated, variant, "wrist_moving_tip", (40.0, 20.0, 30.0), (0.4, 0.7, -0.7),
                          progress, duration)  # fmt: skip


for _fn in (wrist_fixed_tip, wrist_moving_tip):
    SCENARIOS[_fn.__name__] = Scenario(_fn.__name__, "hiab033_wrist", _fn.__doc__.split("\n")[0], _fn)
