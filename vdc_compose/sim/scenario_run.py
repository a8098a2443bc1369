"""Run a scenario file on a variant: bind its names to the variant's joints, build the
references, one plant and one controller per run, close the loop, compute the metrics and
evaluate the acceptance expressions. Nothing here names a variant."""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vdc_compose.scenario import expressions
from vdc_compose.scenario.contact_backlash import (
    ForceMetric,
    FreeSpaceError,
    Learned,
    LinearBaseline,
    OnJoints,
    SteadyStateError,
    default_label,
)
from vdc_compose.scenario.loader import scenario_error
from vdc_compose.scenario.schema import (
    ProportionalBaseline,
    Ratio,
    Scenario,
    Settling,
    Speedup,
    TipBaseline,
    Vdc,
    Worst,
)
from vdc_compose.sim import metrics as library
from vdc_compose.sim import window_metrics
from vdc_compose.sim.closed_loop import ProportionalController, TickSignals, VdcLoopController, run, tick_count
from vdc_compose.sim.kinematics import AXES, TcpKinematics
from vdc_compose.sim.plant import PayloadMount, PlantOptions
from vdc_compose.sim.plant_choice import arm_plant
from vdc_compose.sim.result import ScenarioResult
from vdc_compose.sim.sensors import SensorOptions
from vdc_compose.sim.trajectories import PointToPoint, Ramps, reference_table
from vdc_compose.variant.format import Variant

log = logging.getLogger("vdc_compose.input")

IMU_AXES = (("v_base", ("vx", "vy", "vz", "wx", "wy", "wz")), ("dv_base", ("vx", "vy", "vz", "wx", "wy", "wz")),
            ("pose_base", ("x", "y", "z", "roll", "pitch", "yaw")))  # fmt: skip


def _through(values: list[np.ndarray], point_times: list[float], duration: float, quintic: bool):
    """Moves between consecutive differing values (a hold between equal ones), the last held;
    ``values[0]`` is the start (t = 0), ``values[k]`` is reached at ``point_times[k - 1]``."""
    waypoints, times, t_prev = [values[0]], [], 0.0
    for target, t in zip(values[1:], point_times):
        if not np.array_equal(target, waypoints[-1]):
            waypoints.append(target)
            times.append((t_prev, t))
        t_prev = t
    if not times:  # no move at all: hold the start
        waypoints.append(waypoints[0].copy())
        times.append((0.0, duration))
    return (PointToPoint if quintic else Ramps).through(waypoints, times), times


@dataclass(frozen=True)
class Sines:
    """A reference with sines added to some of its joints."""

    base: object
    terms: tuple[tuple[int, float, float, float], ...]  # joint index, amplitude, omega, start

    def __call__(self, t: float):
        q, dq, ddq = (np.array(v, dtype=float) for v in self.base(t))
        for j, amplitude, omega, start in self.terms:
            if t >= start:
                phase = omega * (t - start)
                q[j] += amplitude * math.sin(phase)
                dq[j] += amplitude * omega * math.cos(phase)
                ddq[j] -= amplitude * omega**2 * math.sin(phase)
        return q, dq, ddq

    def table(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at every time of ``times`` (rows), equal to calling it at each."""
        q, dq, ddq = reference_table(self.base, times)
        for j, amplitude, omega, start in self.terms:
            for r, t in enumerate(times.tolist()):
                if t >= start:
                    phase = omega * (t - start)
                    q[r, j] += amplitude * math.sin(phase)
                    dq[r, j] += amplitude * omega * math.cos(phase)
                    ddq[r, j] -= amplitude * omega**2 * math.sin(phase)
        return q, dq, ddq


@dataclass(frozen=True)
class Hold:
    """A constant joint reference (a Cartesian controller's joint references: the start pose)."""

    q: np.ndarray

    def __call__(self, t: float):
        return self.q, np.zeros_like(self.q), np.zeros_like(self.q)

    def table(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zeros = np.zeros((len(times), self.q.size))
        return np.tile(self.q, (len(times), 1)), zeros, zeros.copy()


@dataclass(frozen=True)
class TcpPlan:
    """The TCP waypoints of a scenario: per waypoint the coordinates given so far (axis index ->
    value), offsets from the start TCP when ``relative``, else positions; the start TCP fills
    what no waypoint has given yet."""

    points: list[dict[int, float]]
    times: list[float]
    relative: bool
    quintic: bool
    solve: list[int]
    axes: list[int] = field(default_factory=list)  # coordinates inverse kinematics matches

    def absolute(self, x0: np.ndarray) -> list[np.ndarray]:
        """The start TCP, then every waypoint as a position."""
        if self.relative:
            return [x0] + [x0 + np.array([p.get(a, 0.0) for a in range(3)]) for p in self.points]
        return [x0] + [np.array([p.get(a, x0[a]) for a in range(3)]) for p in self.points]

    def reference(self, x0: np.ndarray, duration: float):
        return _through(self.absolute(x0), self.times, duration, self.quintic)[0]

    def moves(self, axis: int, x0: np.ndarray) -> tuple[float, float, float] | None:
        """(start of the first move, step, final value) of one coordinate; step and final in
        waypoint coordinates (offsets when relative)."""
        if self.relative:
            values = [0.0] + [p.get(axis, 0.0) for p in self.points]
        else:
            values = [v[axis] for v in self.absolute(x0)]
        starts = [t0 for t0, (a, b) in zip([0.0, *self.times], zip(values, values[1:])) if a != b]
        return None if not starts else (starts[0], values[-1] - values[0], values[-1])


@dataclass(frozen=True)
class Bound:
    """A scenario bound to one variant: the joint order, the start pose and the references."""

    joints: list[str]
    q0: np.ndarray
    reference: object  # t -> (q_d, dq_d, ddq_d); None for TCP waypoints until the start TCP is known
    kinematics: TcpKinematics | None = None
    tcp: TcpPlan | None = None
    sine_terms: tuple = ()
    joint_moves: dict[int, tuple[float, float]] = field(default_factory=dict)  # joint -> (start, step)
    payload: PayloadPlan | None = None


@dataclass(frozen=True)
class PayloadPlan:
    """The scenario's payload on this variant: where it rides and its changes (time [s], mass
    [kg], offset from the TCP [m])."""

    mount: PayloadMount
    changes: tuple[tuple[float, float, tuple[float, float, float]], ...]

    def events(self, plant, rate_hz: float) -> tuple[list, dict]:
        """``(at_start, later)``: the changes at t = 0 (applied before the run starts, so the
        arm starts at rest under the load) and ``{tick: f(t, state)}`` for ``closed_loop.run``;
        a change at ``t`` applies from the first period that starts at or after ``t`` (two
        changes in one period: the later one wins, applied after the earlier)."""
        at_start, later = [], {}
        for t, mass, offset in self.changes:
            tick = math.ceil(t * rate_hz - 1e-9)
            action = lambda mass=mass, offset=offset: plant.set_payload(mass, offset)  # noqa: E731
            if tick == 0:
                at_start.append(action)
                continue
            earlier = later.get(tick)
            later[tick] = (lambda _t, _s, a=action: a()) if earlier is None else (
                lambda t_, s_, a=action, e=earlier: (e(t_, s_), a()))  # fmt: skip
        return at_start, later

    def mass_series(self, time: np.ndarray) -> np.ndarray:
        """The payload mass at every sample time [kg]."""
        mass = np.zeros(time.size)
        for t, value, _ in self.changes:
            mass[time >= t - 1e-9] = value
        return mass


def bind(scenario: Scenario, variant: Variant, warn: bool = False) -> Bound:
    """Check that every name the scenario uses exists in the variant; build the references.
    ``warn``: also log what runs but looks wrong (a waypoint past a joint limit); set by the
    commands' checks before any work (simulate, compose --testbench, sweep), once, and not by
    each run (a sweep's workers) or by the search for the scenarios that fit a variant."""
    joints = [link.joint.name for link in variant.links]
    limits = {link.joint.name: link.joint.limits for link in variant.links}
    actuators = [a.name for a in variant.actuators]

    def known(name: str, path: tuple) -> None:
        if name not in joints:
            raise scenario_error(scenario, path, f"joint '{name}' is not a joint of variant '{variant.name}' "
                                 f"(its joints: {', '.join(joints)})")  # fmt: skip

    references = scenario.references
    joint_points = references.joint_waypoints.points if references.joint_waypoints else ()
    for k, point in enumerate(joint_points):
        for name in point.q:
            known(name, ("references", "joint_waypoints", "points", k, "q", name))
    for name in scenario.initial_q:
        known(name, ("initial_q", name))
    for k, sine in enumerate(references.sines):
        known(sine.joint, ("references", "sines", k, "joint"))
    for i, run_spec in enumerate(scenario.runs()):
        if isinstance(run_spec, ProportionalBaseline | TipBaseline):
            for name in run_spec.gains:
                known(name, ("controllers", i, "gains", name))
        if isinstance(run_spec, TipBaseline) and references.tcp_waypoints is None:
            raise scenario_error(scenario, ("controllers", i), f"run '{run_spec.name}': the tip baseline "
                                 "follows TCP waypoints; give references.tcp_waypoints")  # fmt: skip
        if isinstance(run_spec, TipBaseline) and getattr(variant.reference, "kind", None) != "cartesian_tcp":
            raise scenario_error(scenario, ("controllers", i), f"run '{run_spec.name}': the tip baseline takes "
                                 f"its TCP from a Cartesian reference; variant '{variant.name}' has none")  # fmt: skip
    for i, metric in enumerate(scenario.metrics):
        if isinstance(metric, Worst):
            for name in metric.joints:
                known(name, ("metrics", i, "joints"))
        if isinstance(metric, SteadyStateError | FreeSpaceError):
            key = "steady_state_error" if isinstance(metric, SteadyStateError) else "free_space_error"
            known(getattr(metric, key), ("metrics", i, key))
        if isinstance(metric, OnJoints):
            for k, name in enumerate(metric.joints):
                known(name, ("metrics", i, "joints", k))
        if isinstance(metric, Settling) and not metric.settling_time.startswith("tcp."):
            known(metric.settling_time, ("metrics", i, "settling_time"))
        if metric == "sway_peak_deg" and not any(link.joint.passive for link in variant.links):
            raise scenario_error(scenario, ("metrics", i), f"sway_peak_deg measures passive joints; variant "
                                 f"'{variant.name}' has none")  # fmt: skip
    for name in scenario.plant.machine.friction:
        if name not in actuators:
            raise scenario_error(scenario, ("plant", "machine", "friction", name), f"'{name}' is not an actuator "
                                 f"of variant '{variant.name}' (its actuators: {', '.join(actuators)})")  # fmt: skip
    if joint_points and getattr(variant.reference, "tcp_link", None) and any(
            isinstance(spec, Vdc) for spec in scenario.runs()):  # fmt: skip
        raise scenario_error(scenario, ("references", "joint_waypoints"), f"variant '{variant.name}' follows TCP "
                             "references (x_d.tcp.*): give tcp_waypoints instead of joint_waypoints")  # fmt: skip
    rate_hz = variant.control.rate_hz
    if tick_count(scenario.duration_s, rate_hz) < 2:
        raise scenario_error(scenario, ("duration_s",), f"{scenario.duration_s:g} s is less than two control "
                             f"periods of variant '{variant.name}' ({rate_hz:g} Hz: {2 / rate_hz:g} s)")  # fmt: skip
    if warn:
        _warn_outside_limits(scenario, variant, joint_points)
    _bind_plant_and_controllers(scenario, variant)
    kinematics = _kinematics(scenario, variant)

    # the reference starts at the first waypoint (joints it does not name: 0, kept inside
    # their limits); the plant starts there too unless initial_q says otherwise; passive
    # joints not named hang at rest
    start = {name: min(max(0.0, limits[name].lower), limits[name].upper) for name in joints}
    if joint_points:
        start.update(joint_points[0].q)
    q0 = np.array([{**start, **scenario.initial_q}[name] for name in joints], dtype=float)
    passive_named = all(variant.links[i].joint.name in scenario.initial_q for i in _passive(variant))
    if kinematics is not None and scenario.initial_tcp is not None:
        spec = scenario.initial_tcp
        for name in spec.solve:
            known(name, ("initial_tcp", "solve"))
        try:
            q0 = kinematics.solve(q0, list(spec.p.values()), [AXES.index(a) for a in spec.p],
                                  [joints.index(name) for name in spec.solve])  # fmt: skip
        except ValueError as error:
            raise scenario_error(scenario, ("initial_tcp",), str(error)) from None
    elif kinematics is not None and _passive(variant) and not passive_named:
        q0 = kinematics.hanging(q0)

    if references.tcp_waypoints is not None:
        spec = references.tcp_waypoints
        for name in spec.solve:
            known(name, ("references", "tcp_waypoints", "solve"))
        points, current = [], {}
        for point in spec.points:
            current = {**current, **{AXES.index(axis): float(value) for axis, value in point.p.items()}}
            points.append(current)
        plan = TcpPlan(points, [point.t for point in spec.points], spec.relative, spec.interpolation == "quintic",
                       [joints.index(name) for name in spec.solve], [AXES.index(a) for a in spec.axes])  # fmt: skip
        return Bound(joints, q0, None, kinematics, plan, _sine_terms(scenario, joints),
                     payload=_payload(scenario, variant))  # fmt: skip

    current = dict(start)
    values = [np.array([start[name] for name in joints], dtype=float)]
    for point in joint_points:
        current = {**current, **point.q}
        values.append(np.array([current[name] for name in joints], dtype=float))
    reference, _ = _through(values, [p.t for p in joint_points], scenario.duration_s,
                            references.joint_waypoints.interpolation == "quintic")  # fmt: skip
    joint_moves = {}  # joint -> (start of its first move, its whole step)
    for j in range(len(joints)):
        first = next((seg for seg in reference.segments if seg.target[j] != seg.origin[j]), None)
        if first is not None:
            joint_moves[j] = (first.start, values[-1][j] - values[0][j])
    terms = _sine_terms(scenario, joints)
    return Bound(joints, q0, Sines(reference, terms) if terms else reference, kinematics, None, terms, joint_moves,
                 _payload(scenario, variant))  # fmt: skip


def _warn_outside_limits(scenario: Scenario, variant: Variant, joint_points) -> None:
    """A joint waypoint or initial angle outside the variant's joint limits runs as written
    (the controller is asked for it; the plant's actuator may stop the joint short of it, at
    its cylinder's end), with a warning naming file, line and field: a scenario written for
    another arm often is off in one joint, and nothing else would tell."""
    joints = {link.joint.name: link.joint for link in variant.links}

    def check(name: str, value: float, path: tuple) -> None:
        joint = joints[name]
        low, high = joint.limits.lower, joint.limits.upper
        if not low <= value <= high:
            unit = "rad" if joint.type == "revolute" else "m"
            log.warning("%s", scenario_error(scenario, path, f"{value:g} {unit} is outside the limits "
                        f"[{low:g}, {high:g}] {unit} of joint '{name}' of variant '{variant.name}'; it runs "
                        "as written, and the plant may stop the joint short of it"))  # fmt: skip

    for k, point in enumerate(joint_points):
        for name, value in point.q.items():
            check(name, value, ("references", "joint_waypoints", "points", k, "q", name))
    for name, value in scenario.initial_q.items():
        check(name, value, ("initial_q", name))


def _payload(scenario: Scenario, variant: Variant) -> PayloadPlan | None:
    """Where the scenario's payload rides on ``variant``: the scenario's TCP, else the variant's
    Cartesian reference TCP, else its tool frame; an error naming the field when it has none."""
    if scenario.payload is None:
        return None
    frames = [link.name for link in variant.links] + ([variant.tool.name] if variant.tool is not None else [])
    reference = variant.reference
    if scenario.tcp is not None:
        if scenario.tcp.link not in frames:
            raise scenario_error(scenario, ("tcp", "link"), f"'{scenario.tcp.link}' is not a link or tool of variant "
                                 f"'{variant.name}' (its links and tool: {', '.join(frames)})")  # fmt: skip
        mount = PayloadMount(scenario.tcp.link, tuple(float(v) for v in scenario.tcp.offset))
    elif getattr(reference, "tcp_link", None) is not None:
        mount = PayloadMount(reference.tcp_link, tuple(float(v) for v in reference.tcp_offset))
    elif variant.tool is not None:
        mount = PayloadMount(variant.tool.name)
    else:
        raise scenario_error(scenario, ("payload", "at"), f"the payload rides at the TCP and variant '{variant.name}' "
                             "has none (no Cartesian reference TCP, no tool); give tcp: {link: NAME, offset: "
                             "[x, y, z]}")  # fmt: skip
    changes = tuple((float(e.t_s), float(e.mass_kg), tuple(float(v) for v in e.offset_m))
                    for e in scenario.payload.events)  # fmt: skip
    return PayloadPlan(mount, changes)


def _passive(variant: Variant) -> list[int]:
    return [i for i, link in enumerate(variant.links) if link.joint.passive]


def _sine_terms(scenario: Scenario, joints: list[str]) -> tuple:
    return tuple((joints.index(s.joint), float(s.amplitude), 2 * math.pi * s.frequency_hz, float(s.start_s))
                 for s in scenario.references.sines)  # fmt: skip


def _kinematics(scenario: Scenario, variant: Variant) -> TcpKinematics | None:
    """The TCP the scenario uses (its own, or the variant's Cartesian reference's), when it
    needs one: TCP waypoints, a start pose by inverse kinematics, TCP metrics, or passive joints."""
    needs = scenario.references.tcp_waypoints is not None or scenario.initial_tcp is not None or _uses_tcp(scenario)
    if scenario.tcp is not None:
        return TcpKinematics(variant, scenario.tcp.link, tuple(scenario.tcp.offset))
    reference = variant.reference
    if getattr(reference, "tcp_link", None) is not None:
        return TcpKinematics(variant, reference.tcp_link, tuple(reference.tcp_offset))
    if needs:
        uses = [path for path, used in ((("references", "tcp_waypoints"), scenario.references.tcp_waypoints),
                                        (("initial_tcp",), scenario.initial_tcp)) if used is not None]  # fmt: skip
        message = (f"the scenario uses a TCP and variant '{variant.name}' has no Cartesian reference to take it "
                   "from; give tcp: {link: NAME, offset: [x, y, z]}")  # fmt: skip
        raise scenario_error(scenario, uses[0] if uses else ("metrics",), message)
    if _passive(variant):  # the hanging rest needs no TCP
        last = variant.links[-1].name
        return TcpKinematics(variant, last, (0.0, 0.0, 0.0))
    return None


def _series_elastic(variant: Variant):
    """The series elastic actuator of the variant (it has a spring), or None."""
    return next((a for a in variant.actuators if getattr(a, "spring", None) is not None), None)


def _bind_plant_and_controllers(scenario: Scenario, variant: Variant) -> None:
    """The plant model, the wall, the linear baseline and the backlash switch fit the variant."""
    plant = scenario.plant
    joint_type = {link.joint.name: link.joint.type for link in variant.links}
    hsea = _series_elastic(variant)
    if plant.model == "hsea" or plant.wall is not None:
        path = ("plant", "wall") if plant.wall is not None else ("plant", "model")
        if hsea is None or joint_type.get(hsea.joint) != "prismatic" or len(variant.links) != 1:
            raise scenario_error(scenario, path, "the hsea plant and its wall need a 1-DOF variant whose actuator "
                                 "is a series elastic cylinder on a prismatic joint; "
                                 f"'{variant.name}' has none")  # fmt: skip
        options = plant.options
        changed = [f for f in ("mass_scale", "friction_scale", "valve_scale", "bulk_modulus_scale", "stribeck_ratio")
                   if getattr(options, f) != type(options).model_fields[f].default]  # fmt: skip
        if changed:
            raise scenario_error(scenario, ("plant", "options", changed[0]),
                                 "the hsea plant has no such option (only substeps)")  # fmt: skip
    if plant.model == "gear_backlash" and plant.backlash is not None and plant.backlash.joints:
        from vdc_compose.sim.gear_backlash import gear_specs

        for joint, *values in plant.backlash.per_joint():
            try:
                gear_specs(variant, PlantOptions(backlash_joints=((joint, *values),)))
            except ValueError as error:
                raise scenario_error(scenario, ("plant", "backlash", "joints", joint), str(error)) from None
    elif plant.model == "gear_backlash" and not any(getattr(a, "rack_mass", 0.0) > 0 for a in variant.actuators):
        raise scenario_error(scenario, ("plant", "model"), f"the gear_backlash plant needs a rack-and-pinion "
                             f"actuator with rack_mass > 0; '{variant.name}' has none")  # fmt: skip
    for i, spec in enumerate(scenario.runs()):
        if isinstance(spec, LinearBaseline) and hsea is None:
            raise scenario_error(scenario, ("controllers", i), f"the linear baseline is the P-V controller of a "
                                 f"series elastic actuator; '{variant.name}' has none")  # fmt: skip
        if plant.model == "hsea" and getattr(spec, "plant", None) is not None:
            raise scenario_error(scenario, ("controllers", i, "plant"), "the hsea plant takes no per-run plant "
                                 "options (mass, friction, valve and oil factors are arm plant options)")  # fmt: skip
        if isinstance(spec, Vdc) and not spec.backlash_inverse and not _backlash_joints(variant):
            raise scenario_error(scenario, ("controllers", i, "backlash_inverse"),
                                 f"'{variant.name}' has no backlash inverse to switch off")  # fmt: skip
    for i, metric in enumerate(scenario.metrics):
        if isinstance(metric, ForceMetric | FreeSpaceError) and plant.model != "hsea":
            raise scenario_error(scenario, ("metrics", i), "force and free-space metrics need the hsea plant "
                                 "with a wall (plant: {model: hsea, wall: ...})")  # fmt: skip


def _backlash_joints(variant: Variant) -> list[str]:
    return [a.joint for a in variant.actuators if getattr(a, "backlash", None) is not None]


def companions(scenario: Scenario, variant: Variant) -> dict[str, Variant]:
    """Run name -> the variant to compose for it: the linear baseline is the variant with
    ``controller: linear`` (composed by the pipeline, cached by input hash)."""
    return {spec.name: variant.model_copy(update={"controller": "linear", "name": f"{variant.name}_linear"})
            for spec in scenario.runs() if isinstance(spec, LinearBaseline)}  # fmt: skip


def _plant_options(spec, scenario: Scenario) -> PlantOptions:
    options = getattr(spec, "plant", None) or scenario.plant.options
    gap = scenario.plant.backlash
    extra = {}
    if scenario.plant.model == "gear_backlash" and gap is not None:
        bearing = gap.bearing_friction
        extra = {"backlash_true": gap.gap, "backlash_stiffness": gap.stiffness, "backlash_damping": gap.damping,
                 "bearing_coulomb": bearing.coulomb, "bearing_stribeck_ratio": bearing.stribeck_ratio,
                 "bearing_stribeck_velocity": bearing.stribeck_velocity, "bearing_viscous": bearing.viscous,
                 "bearing_smoothing": bearing.smoothing, "backlash_joints": gap.per_joint()}  # fmt: skip
    return PlantOptions(mass_scale=options.mass_scale, friction_scale=options.friction_scale,
                        valve_scale=options.valve_scale, bulk_modulus_scale=options.bulk_modulus_scale,
                        stribeck_ratio=options.stribeck_ratio, substeps=options.substeps, **extra)  # fmt: skip


def _plant(spec, scenario: Scenario, variant: Variant, **fields):
    """The run's plant, with the probes its metrics read (wall force, compression, gear deflection);
    ``payload_mount`` in ``fields`` for a scenario with a payload (not the hsea rig: the loader refuses it)."""
    model = scenario.plant.model
    if model == "hsea":
        from vdc_compose.sim.hsea_plant import Contact, HseaPlantOptions
        from vdc_compose.sim.series_elastic_rig import SeriesElasticRig
        from vdc_compose.sim.window_metrics import WALL_FORCE

        wall = scenario.plant.wall
        contact = Contact() if wall is None else Contact(wall.position, wall.stiffness, wall.damping)
        options = HseaPlantOptions(contact=contact, substeps=scenario.plant.options.substeps)
        rig = SeriesElasticRig(arm_plant(variant, options, "hsea"))
        return rig, {WALL_FORCE: rig.wall_force, "spring_compression": rig.compression}
    plant = arm_plant(variant, _plant_options(spec, scenario), model, **fields)
    probes = {}
    for k, (i, _) in getattr(plant, "racks", {}).items():
        j = plant.actuators[k].joint_index
        probes[f"gear_deflection.{plant.actuators[k].name}"] = lambda state, i=i, j=j: state[i] - state[j]
    return plant, probes


def machine_variant(scenario: Scenario, variant: Variant) -> Variant:
    """The simulated machine: ``variant`` with the scenario's supply pressure, valve dynamics
    and friction values (the controller keeps the variant's)."""
    machine = scenario.plant.machine
    if machine == type(machine)():
        return variant
    actuators = []
    for actuator in variant.actuators:
        valve = actuator.valve.model_copy(update={k: v for k, v in machine.valves.model_dump().items()
                                                  if v is not None})  # fmt: skip
        update = {"valve": valve}
        if actuator.name in machine.friction:
            cylinder = getattr(actuator, "cylinder", None)
            if cylinder is None:
                raise scenario_error(scenario, ("plant", "machine", "friction", actuator.name),
                                     f"actuator '{actuator.name}' has no piston friction to set")  # fmt: skip
            values = {k: v for k, v in machine.friction[actuator.name].model_dump().items() if v is not None}
            update["cylinder"] = cylinder.model_copy(update={"friction": cylinder.friction.model_copy(update=values)})
        actuators.append(actuator.model_copy(update=update))
    hydraulics = variant.hydraulics
    if machine.supply_pressure is not None:
        if machine.supply_pressure <= hydraulics.tank_pressure:
            raise scenario_error(scenario, ("plant", "machine", "supply_pressure"), "must be above the "
                                 f"variant's tank pressure ({hydraulics.tank_pressure} Pa)")  # fmt: skip
        hydraulics = hydraulics.model_copy(update={"supply_pressure": machine.supply_pressure})
    return variant.model_copy(update={"actuators": tuple(actuators), "hydraulics": hydraulics})


def _controller(spec, generated: Path, variant: Variant, scenario: Scenario, index: int, joints: list[str],
                measured: Variant, tick: TickSignals, extra_sensors=(),
                companions: Mapping[str, Path] | None = None):  # fmt: skip
    if isinstance(spec, TipBaseline):
        return _TipLoop(variant, spec, scenario, index, tick)
    if isinstance(spec, ProportionalBaseline):
        joint_of = [joints.index(a.joint) for a in variant.actuators]
        gains = [spec.gains.get(a.joint, spec.default_gain) for a in variant.actuators]
        return ProportionalController(gains, joint_of)
    from vdc_compose import Controller

    if isinstance(spec, LinearBaseline):
        if not companions or spec.name not in companions:
            raise ValueError(f"run '{spec.name}' needs the composed linear controller: run the scenario through "
                             "pipeline.simulate, or pass companions={name: generated folder}")  # fmt: skip
        generated = companions[spec.name]
    controller = Controller(generated)
    known = {p["name"] for p in controller.manifest["parameters"]}
    for name, value in spec.params.items():
        for parameter in (name, value) if isinstance(value, str) else (name,):
            if parameter not in known:
                raise scenario_error(scenario, ("controllers", index, "params", name),
                                     f"'{parameter}' is not a parameter of the composed controller "
                                     "(manifest.json lists them)")  # fmt: skip
        controller.set_param(name, controller.get_param(value) if isinstance(value, str) else value)
    if getattr(spec, "adapt", False):
        for p in controller.manifest["parameters"]:
            if p["field"].endswith("_adapt"):
                controller.set_param(p["name"], 1.0)
    if not getattr(spec, "backlash_inverse", True):
        for joint in _backlash_joints(variant):
            _backlash_off(controller, f"references.backlash_{joint}")
    if controller.reset() != 0:
        raise scenario_error(scenario, ("controllers", index), "the composed controller refused these parameters")
    hydraulics = measured.hydraulics  # p_s and p_t are sensors: they read the plant's pressures
    return VdcLoopController(controller, joints, [a.name for a in variant.actuators], hydraulics.supply_pressure,
                             hydraulics.tank_pressure, tick=tick, extra_sensors=extra_sensors)  # fmt: skip


def _backlash_off(controller, group: str) -> None:
    """The backlash inverse of P-II switched off: theta_bc fixed at [1, 0, 0] (no adaptation) and
    no jump gain c_k, which reduces the law to ``qdot_r = qdot_d + lambda (q_d - q)`` away from
    ``qdot_d = 0`` (tests/test_backlash.py)."""
    controller.set_param(group, [1.0, 0.0, 0.0])
    controller.set_param(f"{group}_adapt", 0.0)
    switch = controller.get_param(f"{group}_switch")
    switch[3] = 0.0
    controller.set_param(f"{group}_switch", switch)


class _TipLoop:
    """P-I's tip baseline in the loop: it reads the TCP references that ``on_tick`` puts in
    ``tick`` (a Cartesian controller, like a composed VDC with TCP references)."""

    reference_names = tuple(f"x_d.tcp.{axis}" for axis in AXES)

    def __init__(self, variant: Variant, spec: TipBaseline, scenario: Scenario, index: int, tick: TickSignals):
        from vdc_compose.sim.tip_baseline import TipProportionalController

        self.spec, self.tick, self.variant = spec, tick, variant
        self.scenario, self.index = scenario, index
        self.controller = self  # what _cartesian looks at
        self.tip: TipProportionalController | None = None

    def start(self, rest_q: np.ndarray) -> None:
        """The tip's offset from the TCP is taken at the start pose (the load hanging at rest)."""
        from vdc_compose.sim.tip_baseline import TipProportionalController

        try:
            self.tip = TipProportionalController(self.variant, rest_q, self.spec.gains, self.spec.default_gain)
        except ValueError as error:
            raise scenario_error(self.scenario, ("controllers", self.index), str(error)) from None

    def tip_law(self):
        """The same law in C for the block loop (sim/block_loop.TipLaw, loop_block.c)."""
        from vdc_compose.sim.block_loop import TipLaw

        return TipLaw(self.tip.law_data())

    def __call__(self, q, dq, pressures, q_d, dq_d, ddq_d):
        refs = self.tick.references
        x_d = [refs[f"x_d.tcp.{axis}"] for axis in AXES]
        return self.tip(q, dq, pressures, x_d, None, None)


def _cartesian(controller) -> bool:
    names = getattr(getattr(controller, "controller", None), "reference_names", [])
    return any(name.startswith("x_d.") for name in names)


def _tcp_path(plant, kinematics: TcpKinematics, time: np.ndarray, qs: np.ndarray) -> np.ndarray:
    """TCP positions along a run: inertial frame on a moving platform, else the base frame."""
    if hasattr(plant, "tcp_inertial_path"):
        return plant.tcp_inertial_path(qs, time, kinematics.link, kinematics.offset)
    return kinematics.path(qs)


def _joint_reference_from_tcp(bound: Bound, scenario: Scenario, x0: np.ndarray):
    """Joint waypoints that inverse kinematics finds for the TCP waypoints (joint-space controllers)."""
    plan = bound.tcp
    if not plan.solve:
        raise scenario_error(scenario, ("references", "tcp_waypoints", "solve"), "a joint-space controller follows "
                             "TCP waypoints through inverse kinematics: list the joints it moves in solve")  # fmt: skip
    targets = plan.absolute(x0)
    axes = plan.axes or [a for a in range(3) if any(v[a] != targets[0][a] for v in targets[1:])]
    values, q = [bound.q0], bound.q0
    for k, target in enumerate(targets[1:]):
        try:
            q = bound.kinematics.solve(q, target[axes], axes, plan.solve)
        except ValueError as error:
            raise scenario_error(scenario, ("references", "tcp_waypoints", "points", k), str(error)) from None
        values.append(q)
    return _through(values, plan.times, scenario.duration_s, plan.quintic)[0]


def run_scenario(scenario: Scenario, variant: Variant, generated: Path, progress=None,
                 plant_variant: Variant | None = None,
                 companions: Mapping[str, Path] | None = None) -> ScenarioResult:  # fmt: skip
    """Every run of the scenario on the variant, with metrics and acceptance. ``plant_variant``
    (same joints and actuators, other values) is the simulated machine when it differs from
    the controller's ``variant`` (model mismatch); its supply and tank pressures are measured.
    ``companions``: run name -> generated folder of the controllers composed for it (linear)."""
    from vdc_compose.sim.platform import PlatformMotion

    bound = bind(scenario, variant)
    plant_variant = machine_variant(scenario, plant_variant or variant)
    if [link.joint.name for link in plant_variant.links] != bound.joints or [
        a.name for a in plant_variant.actuators
    ] != [a.name for a in variant.actuators]:
        raise ValueError(f"plant variant '{plant_variant.name}' has other joints or actuators than the "
                         f"controller's variant '{variant.name}'")  # fmt: skip
    sensors = scenario.plant.sensors
    sensor_options = SensorOptions(encoder_counts=sensors.encoder_counts,
                                   prismatic_resolution=sensors.prismatic_resolution, filter_hz=sensors.filter_hz,
                                   pressure_noise_std=sensors.pressure_noise_std)  # fmt: skip
    fields = {}
    if scenario.plant.model == "platform":
        m = scenario.plant.platform_motion
        fields["motion"] = PlatformMotion((math.radians(m.roll_deg), m.roll_hz), (math.radians(m.pitch_deg),
                                          m.pitch_hz), (m.heave_m, m.heave_hz))  # fmt: skip
    result = ScenarioResult(scenario.name, variant.name)
    runs = scenario.runs()
    duration = scenario.duration_s
    paths, references = {}, {}
    for i, spec in enumerate(runs):

        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(runs) * duration))

        mount = {"payload_mount": bound.payload.mount} if bound.payload is not None else {}
        plant, probes = _plant(spec, scenario, plant_variant, **fields, **mount)
        events = {}
        if bound.payload is not None:
            at_start, events = bound.payload.events(plant, plant_variant.control.rate_hz)
            for action in at_start:
                action()
        tick = TickSignals()
        controller = _controller(spec, generated, variant, scenario, i, bound.joints, plant_variant, tick,
                                 getattr(plant, "extra_sensors", ()), companions)  # fmt: skip
        outputs = _recorded_outputs(scenario, spec, controller) if isinstance(controller, VdcLoopController) else ()
        result.legends[spec.name] = _legend(spec, scenario)
        reference, on_tick, tcp_reference = bound.reference, None, None
        if bound.tcp is not None:
            x0 = _tcp_path(plant, bound.kinematics, np.array([0.0]), bound.q0[None, :])[0]
            tcp_reference = bound.tcp.reference(x0, duration)
            if _cartesian(controller):
                if bound.sine_terms:
                    raise scenario_error(scenario, ("references", "sines"), "sines add to joint references; "
                                         f"run '{spec.name}' takes TCP references")  # fmt: skip
                reference = Hold(bound.q0.copy())
            else:
                reference = _joint_reference_from_tcp(bound, scenario, x0)
                if bound.sine_terms:
                    reference = Sines(reference, bound.sine_terms)
        elif _cartesian(controller):
            raise scenario_error(scenario, ("references", "joint_waypoints"), f"run '{spec.name}': the composed "
                                 "controller takes TCP references (x_d.tcp.*); give tcp_waypoints")  # fmt: skip
        if isinstance(controller, _TipLoop):  # bind checked it has TCP waypoints
            controller.start(bound.q0)
        on_tick = _imu_and_tcp(plant, controller, spec, tick, tcp_reference if _cartesian(controller) else None)
        trace = run(plant, controller, reference, duration, bound.q0, sensor_options, seed=sensors.seed + i,
                    progress=report, on_tick=on_tick, probes=probes, outputs=outputs, events=events)  # fmt: skip
        result.runs[spec.name] = trace
        if bound.kinematics is not None and (bound.tcp is not None or _uses_tcp(scenario)):
            paths[spec.name] = _tcp_path(plant, bound.kinematics, trace.time, trace.q)
            if tcp_reference is not None:
                references[spec.name] = reference_table(tcp_reference, trace.time)[0]
    _metrics(scenario, variant, bound, result, paths, references)
    _contact_series(scenario, result)
    if bound.payload is not None:
        _payload_series(bound.payload, result)
    result.notes.extend(scenario.notes)
    for i, text in enumerate(scenario.acceptance):
        try:
            result.acceptance[text] = expressions.evaluate(text, result.metrics)
        except expressions.ExpressionError as error:
            raise scenario_error(scenario, ("acceptance", i), str(error)) from None
    return result


def _estimate_output(variant: Variant) -> str:
    """The controller output of the spring's estimate of the contact force."""
    return f"f_e.{_series_elastic(variant).joint}"


def _recorded_outputs(scenario: Scenario, spec, controller: VdcLoopController) -> tuple[str, ...]:
    """The controller outputs the metrics read, every tick: learned parameters, the force estimate."""
    names = [o["name"] for o in controller.controller.manifest["outputs"]]
    wanted = []
    for metric in scenario.metrics:
        if isinstance(metric, Learned) and metric.run == spec.name:
            wanted += [n for n in names if n.startswith(metric.learned + ".")]
    if scenario.plant.model == "hsea":
        estimate = f"f_e.{controller.joints[0]}"
        wanted += [estimate] if estimate in names else []
    return tuple(dict.fromkeys(wanted))


def _window_metric(metric, scenario: Scenario, variant: Variant, bound: Bound, result: ScenarioResult) -> dict:
    """The values of one windowed metric (contact_backlash.py) over the runs."""
    segments = getattr(bound.reference, "segments", ())  # none for TCP waypoints (a learned metric needs none)
    joint_type = {link.joint.name: link.joint.type for link in variant.links}
    out = {}
    if isinstance(metric, Learned):
        trace = result.runs[metric.run]
        values = window_metrics.learned(trace, metric.learned)
        if not values:
            raise scenario_error(scenario, ("metrics", scenario.metrics.index(metric), "learned"),
                                 f"run '{metric.run}' has no output named {metric.learned}.*")  # fmt: skip
        out.update({f"{metric.label}_final.{name}": value for name, value in values.items()})
        series = {name[len(metric.learned) + 1 :]: (trace.time, values) for name, values in trace.signals.items()
                  if name.startswith(metric.learned + ".")}  # fmt: skip
        result.series[metric.label] = (f"{metric.learned} (learned)", series)
        return out
    for run_name, trace in result.runs.items():
        if isinstance(metric, SteadyStateError):
            joint = metric.steady_state_error
            prismatic = joint_type[joint] == "prismatic"
            windows = (window_metrics.hold_windows(segments, scenario.duration_s, metric.window_s)
                       if metric.windows == "holds" else metric.windows)  # fmt: skip
            value = window_metrics.steady_state_error(trace, bound.joints.index(joint), windows, prismatic,
                                                      metric.signed, metric.over_windows, metric.last)  # fmt: skip
            out[f"{default_label(metric, prismatic)}.{run_name}"] = value
        elif isinstance(metric, ForceMetric):
            out[f"{default_label(metric)}.{run_name}"] = window_metrics.force(
                trace, metric.force, _estimate_output(variant), metric.statistic, metric.window
            )
        elif isinstance(metric, FreeSpaceError):
            joint = metric.free_space_error
            wall = scenario.plant.wall
            approach, back = window_metrics.free_space_error(
                trace, bound.joints.index(joint), segments, wall.position if wall else float("inf"),
                metric.settle_s, joint_type[joint] == "prismatic")  # fmt: skip
            out[f"{metric.label}.{run_name}.positive"], out[f"{metric.label}.{run_name}.negative"] = approach, back
    return out


def _contact_series(scenario: Scenario, result: ScenarioResult) -> None:
    """Plots of the wall force, the spring compression and the gear deflection, per run."""
    from vdc_compose.sim.window_metrics import WALL_FORCE

    for run_name, trace in result.runs.items():
        gears = [key for key in trace.signals if key.startswith("gear_deflection.")]
        for key, values in trace.signals.items():
            line = run_name
            if key == WALL_FORCE:
                stem, label, shown = "contact_force", "contact force on the wall [N]", values
            elif key == "spring_compression":
                stem, label, shown = "spring_compression", "spring compression [mm]", 1e3 * values
            elif key in gears:
                stem, label, shown = "gear_deflection", "gear drive side minus joint, theta_m - q [mrad]", 1e3 * values
                line = f"{run_name}.{key.split('.', 1)[1]}" if len(gears) > 1 else run_name
            else:
                continue
            result.series.setdefault(stem, (label, {}))[1][line] = (trace.time, shown)


def _payload_series(plan: PayloadPlan, result: ScenarioResult) -> None:
    """The payload's plot and a note saying where it rides and when it changes."""
    time = next(iter(result.runs.values())).time
    result.series["payload"] = ("payload at the TCP [kg]", {"plant (not told to the controllers)":
                                                          (time, plan.mass_series(time))})  # fmt: skip
    changes = ", ".join(f"{mass:g} kg at t = {t:g} s" for t, mass, _ in plan.changes)
    result.notes.append(f"payload at {plan.mount.frame} + {list(plan.mount.offset)} m: {changes}")


def _uses_tcp(scenario: Scenario) -> bool:
    return any(isinstance(m, Settling) and m.settling_time.startswith("tcp.") for m in scenario.metrics)


def _imu_and_tcp(plant, controller, spec, tick: TickSignals, tcp_reference):
    """The per-tick update of ``tick``: the platform's IMU signals (zero when the run ignores
    the base motion) and the TCP references of a Cartesian controller."""
    names = set(getattr(getattr(controller, "controller", None), "sensor_names", []))
    imu = hasattr(plant, "base_twist") and "v_base.vx" in names
    if not imu and tcp_reference is None:
        return None
    measured = not (isinstance(spec, Vdc) and spec.base_motion == "ignored")

    def on_tick(t: float, state) -> None:
        if imu:
            twist, twist_rate = plant.base_twist(t)
            pose = plant.motion.pose(t)
            for (signal, axes), values in zip(IMU_AXES, (twist, twist_rate, pose)):
                for axis, value in zip(axes, values):
                    tick.sensors[f"{signal}.{axis}"] = value if measured else 0.0
        if tcp_reference is not None:
            x_d, dx_d, ddx_d = tcp_reference(t)
            refs = {}
            for c, axis in enumerate(AXES):
                refs.update({f"x_d.tcp.{axis}": x_d[c], f"dx_d.tcp.{axis}": dx_d[c], f"ddx_d.tcp.{axis}": ddx_d[c]})
            tick.references = refs

    def table(times: np.ndarray) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
        """What ``on_tick`` sets at every time of ``times``: sensors and references by name."""
        sensors, refs = {}, None
        if imu:
            if measured:
                twists = [plant.base_twist(t) for t in times.tolist()]
                columns = (np.array([w[0] for w in twists]), np.array([w[1] for w in twists]),
                           plant.motion.poses(times))  # fmt: skip
            for c, (signal, axes) in enumerate(IMU_AXES):
                values = columns[c] if measured else np.zeros((len(times), len(axes)))
                sensors.update({f"{signal}.{axis}": values[:, a] for a, axis in enumerate(axes)})
        if tcp_reference is not None:
            x_d, dx_d, ddx_d = reference_table(tcp_reference, times)
            refs = {}
            for c, axis in enumerate(AXES):
                refs.update({f"x_d.tcp.{axis}": x_d[:, c], f"dx_d.tcp.{axis}": dx_d[:, c],
                             f"ddx_d.tcp.{axis}": ddx_d[:, c]})  # fmt: skip
        return sensors, refs

    on_tick.time_only = True  # reads only t: the block loop evaluates it ahead (closed_loop.run)
    on_tick.table = table
    return on_tick


def _legend(spec, scenario: Scenario) -> str:
    """One line saying what a run is, for the plots' legends."""
    if isinstance(spec, ProportionalBaseline | TipBaseline):
        gains = ", ".join(f"{j} {g:g}" for j, g in spec.gains.items()) or f"{spec.default_gain:g} each"
        what = "tip P control (P-I's baseline)" if isinstance(spec, TipBaseline) else "joint P control"
        return f"{spec.name}: {what}, k_p {gains}"
    parts = ["composed linear P-V controller (no certificate)" if isinstance(spec, LinearBaseline) else "composed VDC"]
    if getattr(spec, "adapt", False):
        parts.append("adaptation on")
    if getattr(spec, "plant", None) is not None:
        parts.append("plant off nominal")
    if getattr(spec, "base_motion", "measured") == "ignored":
        parts.append("told the base is still")
    if not getattr(spec, "backlash_inverse", True):
        parts.append("backlash inverse off")
    if spec.params:
        parts.append(", ".join(f"{k.split('.')[-1]} = {v}" for k, v in spec.params.items()))
    return f"{spec.name}: {', '.join(parts)}"


def _metrics(scenario: Scenario, variant: Variant, bound: Bound, result: ScenarioResult, paths: dict,
             references: dict) -> None:  # fmt: skip
    settled: dict[str, float] = {}
    # metrics of a run first, then those that combine them (ratios, worst, speedup)
    combined = (Ratio, Worst, Speedup)
    ordered = [m for m in scenario.metrics if not isinstance(m, combined)]
    for metric in ordered + [m for m in scenario.metrics if isinstance(m, combined)]:
        if metric in ("tcp_error_rms_mm", "tcp_error_max_mm"):
            for name in result.runs:
                rms, peak = library.tcp_error_mm(paths[name], references[name])
                result.metrics[f"{metric}.{name}"] = rms if metric == "tcp_error_rms_mm" else peak
                norm = 1e3 * np.sqrt(np.sum((paths[name] - references[name]) ** 2, axis=1))
                plot = result.series.setdefault("tcp_error", ("TCP distance from its reference [mm]", {}))
                plot[1][name] = (result.runs[name].time, norm)
        elif metric == "sway_peak_deg":
            passive = _passive_indices(bound, result)
            for name, trace in result.runs.items():
                result.metrics[f"sway_peak_deg.{name}"] = library.sway_peak_deg(trace, passive, bound.q0)
                result.series.setdefault("sway", ("sway angles [deg]", {}))[1].update(
                    {f"{name}.{trace.joint_names[j]}": (trace.time, np.degrees(trace.q[:, j] - bound.q0[j]))
                     for j in passive})  # fmt: skip
        elif metric == "backlash_true":
            options = _plant_options(scenario.runs()[0], scenario)
            result.metrics["backlash_true"] = options.backlash_true
            for joint, gap, *_ in options.backlash_joints:
                result.metrics[f"backlash_true.{joint}"] = gap
        elif isinstance(metric, str):
            for name, trace in result.runs.items():
                result.metrics.update(library.of_run(metric, name, trace))
        elif isinstance(metric, OnJoints):
            for name, trace in result.runs.items():
                values = library.of_run(metric.metric, name, trace)
                result.metrics.update({f"{metric.metric}.{name}.{j}": values[f"{metric.metric}.{name}.{j}"]
                                       for j in metric.joints})  # fmt: skip
        elif isinstance(metric, SteadyStateError | ForceMetric | FreeSpaceError | Learned):
            result.metrics.update(_window_metric(metric, scenario, variant, bound, result))
        elif isinstance(metric, Ratio):
            if metric.ratio.startswith("tcp_error"):
                of, over = (result.metrics[f"{metric.ratio}.{name}"] for name in (metric.of, metric.over))
                result.metrics[f"ratio.{metric.of}_over_{metric.over}"] = of / over
            else:
                result.metrics.update(library.ratio(result.metrics, metric.ratio, metric.of, metric.over,
                                                    bound.joints))  # fmt: skip
        elif isinstance(metric, Worst):
            result.metrics.update(library.worst(result.metrics, metric.worst, metric.joints, metric.label))
        elif isinstance(metric, Settling):
            settled.update(_settling(metric, scenario, bound, result, paths, references))
        elif isinstance(metric, Speedup):
            start = settled.get("start", 0.0)
            value, lower = library.speedup(result.metrics[f"settling_time_s.{metric.over}{settled['suffix']}"],
                                           result.metrics[f"settling_time_s.{metric.of}{settled['suffix']}"],
                                           scenario.duration_s - start)  # fmt: skip
            result.metrics["speedup"] = value
            result.metrics["speedup_is_lower_bound"] = 1.0 if lower else 0.0
            if lower:
                result.notes.append(f"{metric.over} did not settle within {scenario.duration_s - start:g} s; "
                                    "speedup is a lower bound")  # fmt: skip


def _passive_indices(bound: Bound, result: ScenarioResult) -> list[int]:
    variant_links = bound.kinematics.variant.links
    return [i for i, link in enumerate(variant_links) if link.joint.passive]


def _settling(metric: Settling, scenario: Scenario, bound: Bound, result: ScenarioResult, paths: dict,
              references: dict) -> dict:  # fmt: skip
    signal = metric.settling_time
    if signal.startswith("tcp."):
        axis = AXES.index(signal[4:])
        x0 = {name: path[0] for name, path in paths.items()}
        moves = bound.tcp.moves(axis, next(iter(x0.values()))) if bound.tcp is not None else None
        if moves is None:
            raise scenario_error(scenario, ("metrics", scenario.metrics.index(metric), "settling_time"),
                                 f"the TCP waypoints do not move {signal}")  # fmt: skip
        start, step, final = moves
        values = {name: paths[name][:, axis] for name in result.runs}
        finals = {name: (x0[name][axis] + final) if bound.tcp.relative else final for name in result.runs}
        suffix, unit, scale = "", "m", 1.0
    else:
        j = bound.joints.index(signal)
        if j not in bound.joint_moves:
            raise scenario_error(scenario, ("metrics", scenario.metrics.index(metric), "settling_time"),
                                 f"the joint waypoints do not move {signal}")  # fmt: skip
        start, step = bound.joint_moves[j]
        values = {name: trace.q[:, j] for name, trace in result.runs.items()}
        finals = {name: trace.q_d[-1, j] for name, trace in result.runs.items()}
        suffix, unit, scale = f".{signal}", "deg", 180 / math.pi
    band = metric.threshold * abs(step)
    for name, trace in result.runs.items():
        result.metrics[f"settling_time_s.{name}{suffix}"] = library.settling_time(trace.time, values[name],
                                                                                 finals[name], band, start)  # fmt: skip
        result.metrics[f"overshoot_{unit}.{name}{suffix}"] = scale * library.overshoot(values[name], finals[name],
                                                                                       step)  # fmt: skip
        label = f"TCP {signal[4:]} [m]" if unit == "m" else f"joint {signal} [rad or m]"
        plot = result.series.setdefault(signal.replace(".", "_"), (label, {}))[1]
        plot[name] = (trace.time, values[name])
    if unit == "m" and references:
        name, reference = next(iter(references.items()))
        plot["reference"] = (result.runs[name].time, reference[:, axis])
    result.notes.append(f"settling band {metric.threshold:.0%} of the {abs(step):g} step around the goal; "
                        f"settling time counted from the start of the move at t = {start:g} s")  # fmt: skip
    return {"start": start, "suffix": suffix}
