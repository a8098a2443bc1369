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

from vdc_compose.sim.closed_loop import ProportionalController, Trace, VdcLoopController, run
from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS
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


# -- backlash (P-II section 7) --------------------------------------------------------

BACKLASH_HOLD = 2.0  # s at each waypoint after its ramp
BACKLASH_WINDOW = 1.0  # s: the steady-state window is the last second of every hold
THETA_BC = ("inverse_slope", "right_offset", "left_offset")  # [1/m, c_r, c_l]


BACKLASH_CYCLE = (10.0, 0.0, -10.0, 0.0)  # deg, slew waypoints of one cycle (P-II Fig. 5)


def backlash_reference(ramp: float, cycles: int, hold: float = BACKLASH_HOLD, start: float = 0.5,
                       cycle: tuple[float, ...] = BACKLASH_CYCLE):  # fmt: skip
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg (quintic ramps of ``ramp`` s, each followed by a
    ``hold``), ``cycles`` times; lift and tilt held. Returns the reference, its duration,
    the steady-state windows ``(t0, t1)`` (the last ``BACKLASH_WINDOW`` of every hold) and q0."""
    q0 = np.array([0.0, 0.3, -1.2])
    slew = [0.0] + [math.radians(d) for _ in range(cycles) for d in cycle]
    points = [np.array([s, q0[1], q0[2]]) for s in slew]
    times, windows, t = [], [], start
    for _ in slew[1:]:
        times.append((t, t + ramp))
        t += ramp + hold
        windows.append((t - min(BACKLASH_WINDOW, hold), t))
    return PointToPoint.through(points, times), t, windows, q0


def _backlash_off(loop: VdcLoopController) -> VdcLoopController:
    """Baseline: the same generated controller with the backlash inverse switched off:
    theta_bc fixed at [1, 0, 0] (no adaptation) and no jump gain c_k, which reduces the
    law to ``qdot_r = qdot_d + lambda (q_d - q)`` away from ``qdot_d = 0`` (test_backlash.py)."""
    c = loop.controller
    c.set_param("references.backlash_slew", [1.0, 0.0, 0.0])
    c.set_param("references.backlash_slew_adapt", 0.0)
    switch = c.get_param("references.backlash_slew_switch")
    switch[3] = 0.0
    c.set_param("references.backlash_slew_switch", switch)
    if c.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    return loop


def backlash_cycles(generated: Path, variant: Variant, ramp: float, name: str, cycles: int = 4,
                    progress=None, options: PlantOptions | None = None, hold: float = BACKLASH_HOLD,
                    cycle: tuple[float, ...] = BACKLASH_CYCLE) -> ScenarioResult:  # fmt: skip
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg, four cycles, on a plant with a true gear gap;
    VDC with the adaptive backlash inverse vs the same controller with it switched off."""
    options = options or PlantOptions(substeps=BACKLASH_SUBSTEPS)
    reference, duration, windows, q0 = backlash_reference(ramp, cycles, hold, cycle=cycle)
    joint = next(a.joint for a in variant.actuators if getattr(a, "backlash", None) is not None)
    j = [link.joint.name for link in variant.links].index(joint)
    group = f"theta_hat.backlash_{joint}"
    result = ScenarioResult(name, variant.name)
    loops = {"compensated": _vdc(generated, variant, adapt=False),
             "baseline": _backlash_off(_vdc(generated, variant, adapt=False))}  # fmt: skip
    for i, (run_name, loop) in enumerate(loops.items()):
        estimates = []

        def controller(*signals, loop=loop, estimates=estimates):
            command = loop(*signals)
            estimates.append([loop.last_outputs[f"{group}.{p}"] for p in THETA_BC])
            return command

        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(loops) * duration))

        plant = arm_plant(variant, options, "gear_backlash", deflections=[])
        trace = run(plant, controller, reference, duration, q0, seed=1 + i, progress=report)
        result.runs[run_name] = trace
        # deflection after each period, aligned with the trace's samples (taken before the period)
        deflection = np.concatenate([[0.0], np.array(plant.deflections)[:-1, 0]])
        result.series.setdefault("gear_deflection", ("rack minus joint angle, theta_m - q [mrad]", {
            "gap edge +b/2": (trace.time, np.full(trace.time.size, 500 * options.backlash_true)),
            "gap edge -b/2": (trace.time, np.full(trace.time.size, -500 * options.backlash_true))}))[1][run_name] = (
            trace.time, 1e3 * deflection)  # fmt: skip
        estimates = np.array(estimates)
        error = np.degrees(np.abs(trace.q_d[:, j] - trace.q[:, j]))
        held = [error[(trace.time >= t0) & (trace.time < t1)].mean() for t0, t1 in windows]
        result.metrics[f"steady_state_error_deg.{run_name}"] = float(np.mean(held))
        result.metrics[f"steady_state_error_deg_last_cycle.{run_name}"] = float(np.mean(held[-len(cycle) :]))
        result.metrics[f"steady_state_error_max_deg.{run_name}"] = float(np.max(held))
        result.metrics[f"rmse_deg.{run_name}.{joint}"] = float(rmse_deg(trace)[j])
        if run_name == "compensated":
            for k, p in enumerate(THETA_BC):
                result.metrics[f"theta_bc_final.{p}"] = float(estimates[-1, k])
            result.series["theta_bc"] = ("adapted backlash offsets c_r, c_l [mrad]", {
                "c_r": (trace.time, 1e3 * estimates[:, 1]), "c_l": (trace.time, 1e3 * estimates[:, 2])})  # fmt: skip
    result.metrics["backlash_true"] = options.backlash_true
    result.metrics["ratio.compensated_over_baseline"] = (
        result.metrics["steady_state_error_deg.compensated"] / result.metrics["steady_state_error_deg.baseline"]
    )
    return result


def backlash_6s(generated: Path, variant: Variant, progress=None) -> ScenarioResult:
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg, 6 s ramps, four cycles, true gear gap;
    adaptive backlash inverse vs none."""
    return backlash_cycles(generated, variant, 6.0, "backlash_6s", progress=progress)


def backlash_3s(generated: Path, variant: Variant, progress=None) -> ScenarioResult:
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg, 3 s ramps, four cycles, true gear gap;
    adaptive backlash inverse vs none."""
    return backlash_cycles(generated, variant, 3.0, "backlash_3s", progress=progress)


for _scenario in (backlash_6s, backlash_3s):
    SCENARIOS[_scenario.__name__] = Scenario(
        _scenario.__name__, "hiab033_backlash", _scenario.__doc__.split("\n")[0], _scenario
    )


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


# -- hydraulic series elastic actuator (P-V, P-VI): contact with stiff and soft obstacles --------


HSEA_START, HSEA_GOAL = 0.10, 0.32  # m; the obstacle is at 0.30 m (hsea_plant.STIFF, SOFT)
HSEA_MOVES = ((0.5, 4.5), (8.0, 12.0))  # quintic out (into the obstacle), hold, back
HSEA_DURATION = 13.0
HSEA_HOLD = (7.0, 8.0)  # s, window of the static metrics (the end of the hold)


def _hsea_controller(generated: Path, **params):
    from vdc_compose import Controller

    controller = Controller(generated)
    for name, value in params.items():
        controller.set_param(name, value)
    if controller.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    return controller


def linear_companion(variant: Variant) -> Variant:
    """The same rig with ``controller: linear`` (the P-V design), composed by the pipeline."""
    return variant.model_copy(update={"controller": "linear", "name": f"{variant.name}_linear"})


HSEA_FILTER_HZ = 24.0  # rate filters of the HSEA sensors (second order)


def hsea_run(plant, controller, reference, duration: float, seed: int = 1, progress=None,
             filter_hz: float | None = None):
    """Close the 1 kHz loop around a generated HSEA controller; returns the trace and the
    true contact force, spring compression and estimated contact force per tick."""
    from vdc_compose.sim.sensors import SensorModel, SensorOptions

    actuator, joint = plant.actuator.name, plant.actuator.joint
    period = 1.0 / plant.variant.control.rate_hz
    x0 = reference(0.0)[0][0]
    state = plant.initial_state(x0)
    # Heidenhain load encoder and MTS compression sensor: 1 um; 24 Hz filters on the rates.
    options = SensorOptions(prismatic_resolution=1e-6, filter_hz=filter_hz or HSEA_FILTER_HZ)
    sensors = SensorModel(["prismatic", "prismatic"], 1, period, options, seed, [x0, 0.0], state[4:6])
    out = {key: [] for key in ("t", "q", "q_d", "u", "p", "status", "f_env", "x_sp", "f_e")}
    for k in range(int(round(duration / period))):
        t = k * period
        x_d, dx_d, ddx_d = reference(t)
        x_sp = plant.compression(state)
        positions, rates, pressures = sensors.measure(np.array([state[0], x_sp]),
                                                      np.array([state[1], state[3] - state[1]]), state[4:6])
        signals = {f"q.{joint}": positions[0], f"dq.{joint}": rates[0], f"x_sp.{actuator}": positions[1],
                   f"dx_sp.{actuator}": rates[1], f"p_a.{actuator}": pressures[0], f"p_b.{actuator}": pressures[1],
                   "p_s": plant.supply, "p_t": plant.tank}  # fmt: skip
        result = controller.step(signals, {f"q_d.{joint}": x_d[0], f"dq_d.{joint}": dx_d[0],
                                           f"ddq_d.{joint}": ddx_d[0]})  # fmt: skip
        command = result[f"u.{actuator}"]
        out["t"].append(t)
        out["q"].append([state[0]])
        out["q_d"].append([x_d[0]])
        out["u"].append([command])
        out["p"].append(state[4:6].copy())
        out["status"].append(result["status"])
        out["f_env"].append(plant.options.contact.force(state[0], state[1]))
        out["x_sp"].append(x_sp)
        out["f_e"].append(result[f"f_e.{joint}"])
        state = plant.step(state, command, period)
        if not np.all(np.isfinite(state)):
            raise FloatingPointError(f"the plant state became non-finite at t = {t:.3f} s")
        if progress is not None and k % 100 == 0:
            progress(t)
    trace = Trace(np.array(out["t"]), np.array(out["q"]), np.array(out["q_d"]), np.array(out["u"]),
                  np.array(out["p"]), np.array(out["status"]), [joint], [actuator], (joint,))  # fmt: skip
    return trace, {key: np.array(out[key]) for key in ("f_env", "x_sp", "f_e")}


def hsea_contact(generated: Path, variant: Variant, contact, progress=None, duration: float = HSEA_DURATION,
                 runs: tuple[str, ...] = ("impedance", "baseline", "linear"),
                 companions: Mapping[str, Path] | None = None) -> ScenarioResult:  # fmt: skip
    """Quintic load move 0.10 -> 0.32 m into an obstacle at 0.30 m, hold, back (P-VI Figs. 5-9);
    VDC + impedance vs VDC without it (D_d = 0) vs the P-V linear controller with PBIC
    (``companions["linear"]``: its generated folder, see ``pipeline.run_scenario``)."""
    from vdc_compose.sim.hsea_plant import HseaPlantOptions

    companions = companions or {}
    if "linear" in runs and "linear" not in companions:
        raise ValueError("the 'linear' run needs the composed linear controller: run the scenario through "
                         "pipeline.run_scenario, or pass companions={'linear': folder}")  # fmt: skip

    joint = variant.actuators[0].joint
    reference = PointToPoint.through([[HSEA_START], [HSEA_GOAL], [HSEA_START]], list(HSEA_MOVES))
    makers = {
        "impedance": lambda: _hsea_controller(generated),
        "baseline": lambda: _hsea_controller(generated, **{f"references.impedance_{joint}": 0.0}),
        "linear": lambda: _hsea_controller(companions["linear"]),
    }
    result = ScenarioResult("", variant.name)
    for i, name in enumerate(runs):
        plant = arm_plant(variant, HseaPlantOptions(contact=contact), "hsea")

        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(runs) * duration))

        trace, extra = hsea_run(plant, makers[name](), reference, duration, seed=1 + i, progress=report)
        result.runs[name] = trace
        time, error = trace.time, (trace.q_d - trace.q)[:, 0]
        touching = np.flatnonzero(extra["f_env"] > 0)
        before = time < (time[touching[0]] if touching.size else HSEA_MOVES[0][1])
        # the return, once the reference is back in free space (left of the obstacle) and the load off it
        after = (time > (time[touching[-1]] if touching.size else HSEA_MOVES[1][0])) & (time > HSEA_MOVES[1][0])
        after &= (trace.q_d[:, 0] < contact.position) & (time <= HSEA_MOVES[1][1] + 0.5)
        hold = (time >= HSEA_HOLD[0]) & (time < HSEA_HOLD[1])
        m = result.metrics
        m[f"peak_contact_force_n.{name}"] = float(extra["f_env"].max())
        m[f"static_contact_force_n.{name}"] = float(extra["f_env"][hold].mean())
        m[f"free_space_error_mm.{name}.positive"] = float(1e3 * np.abs(error[before]).max())
        m[f"free_space_error_mm.{name}.negative"] = float(1e3 * np.abs(error[after]).max()) if after.any() else math.nan
        m[f"static_error_mm.{name}"] = float(1e3 * error[hold].mean())
        m[f"force_estimate_error_n.{name}"] = float(np.abs(extra["f_e"][hold] - extra["f_env"][hold]).mean())
        for stem, label, values in (("contact_force", "contact force on the obstacle [N]", extra["f_env"]),
                                    ("load_position", "load position [mm]", 1e3 * trace.q[:, 0]),
                                    ("spring_compression", "spring compression [mm]", 1e3 * extra["x_sp"])):
            result.series.setdefault(stem, (label, {}))[1][name] = (time, values)
    result.series["load_position"][1]["reference"] = (time, 1e3 * trace.q_d[:, 0])
    result.series["load_position"][1]["obstacle"] = (time, np.full(time.shape, 1e3 * contact.position))
    if "impedance" in runs and "baseline" in runs:
        result.metrics["ratio.impedance_over_baseline"] = (
            result.metrics["peak_contact_force_n.impedance"] / result.metrics["peak_contact_force_n.baseline"])
    if "linear" in runs and "baseline" in runs:
        result.metrics["ratio.linear_over_baseline"] = (
            result.metrics["peak_contact_force_n.linear"] / result.metrics["peak_contact_force_n.baseline"])
    result.notes.append(f"obstacle at {contact.position} m ({contact.stiffness:g} N/m, {contact.damping:g} N s/m); "
                        f"static metrics over t in {HSEA_HOLD} s; free-space errors before the first contact and on "
                        "the return once the reference is left of the obstacle")  # fmt: skip
    return result


def hsea_stiff_contact(generated: Path, variant: Variant, progress=None, **kwargs) -> ScenarioResult:
    """HSEA load into a stiff obstacle (20 000 N/mm): impedance vs no impedance vs linear P-V."""
    from vdc_compose.sim.hsea_plant import STIFF

    result = hsea_contact(generated, variant, STIFF, progress, **kwargs)
    result.scenario = "hsea_stiff_contact"
    return result


def hsea_soft_contact(generated: Path, variant: Variant, progress=None, **kwargs) -> ScenarioResult:
    """HSEA load into a soft obstacle (200 N/mm): impedance vs no impedance vs linear P-V."""
    from vdc_compose.sim.hsea_plant import SOFT

    result = hsea_contact(generated, variant, SOFT, progress, **kwargs)
    result.scenario = "hsea_soft_contact"
    return result


for _fn in (hsea_stiff_contact, hsea_soft_contact):
    SCENARIOS[_fn.__name__] = Scenario(_fn.__name__, "hsea_1dof", _fn.__doc__.split("\n")[0], _fn,
                                       {"linear": linear_companion})
