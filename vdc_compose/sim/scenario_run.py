"""Run a scenario file on a variant: bind its names to the variant's joints, build the
references, one plant and one controller per run, close the loop, compute the metrics and
evaluate the acceptance expressions. Nothing here names a variant."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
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
from vdc_compose.scenario.schema import ProportionalBaseline, Ratio, Scenario, Vdc, Worst
from vdc_compose.sim import metrics as library
from vdc_compose.sim import window_metrics
from vdc_compose.sim.closed_loop import ProportionalController, VdcLoopController, run
from vdc_compose.sim.plant import PlantOptions
from vdc_compose.sim.scenarios import ScenarioResult, arm_plant
from vdc_compose.sim.sensors import SensorOptions
from vdc_compose.sim.trajectories import PointToPoint, Ramps
from vdc_compose.variant.format import Variant


@dataclass(frozen=True)
class Bound:
    """A scenario bound to one variant: the joint order and the reference of every joint."""

    joints: list[str]
    q0: np.ndarray
    reference: object  # t -> (q_d, dq_d, ddq_d)


def bind(scenario: Scenario, variant: Variant) -> Bound:
    """Check that every name the scenario uses exists in the variant; build the references."""
    joints = [link.joint.name for link in variant.links]
    limits = {link.joint.name: link.joint.limits for link in variant.links}

    def known(name: str, path: tuple) -> None:
        if name not in joints:
            raise scenario_error(scenario, path, f"joint '{name}' is not a joint of variant '{variant.name}' "
                                 f"(its joints: {', '.join(joints)})")  # fmt: skip

    points = scenario.references.joint_waypoints.points
    for k, point in enumerate(points):
        for name in point.q:
            known(name, ("references", "joint_waypoints", "points", k, "q", name))
    for name in scenario.initial_q:
        known(name, ("initial_q", name))
    for i, run_spec in enumerate(scenario.runs()):
        if isinstance(run_spec, ProportionalBaseline):
            for name in run_spec.gains:
                known(name, ("controllers", i, "gains", name))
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
    _bind_plant_and_controllers(scenario, variant)

    # the reference starts at the first waypoint (joints it does not name: 0, kept inside
    # their limits); the plant starts there too unless initial_q says otherwise
    start = {name: min(max(0.0, limits[name].lower), limits[name].upper) for name in joints}
    start.update(points[0].q)
    q0 = np.array([{**start, **scenario.initial_q}[name] for name in joints], dtype=float)
    current = dict(start)
    waypoints, times, t_prev = [np.array([start[name] for name in joints], dtype=float)], [], 0.0
    for point in points:
        current = {**current, **point.q}
        target = np.array([current[name] for name in joints], dtype=float)
        if not np.array_equal(target, waypoints[-1]):  # a move; between moves the trajectory holds
            waypoints.append(target)
            times.append((t_prev, point.t))
        t_prev = point.t
    if not times:  # no move at all: hold the first waypoint
        waypoints.append(waypoints[0].copy())
        times.append((0.0, scenario.duration_s))
    kind = PointToPoint if scenario.references.joint_waypoints.interpolation == "quintic" else Ramps
    return Bound(joints, q0, kind.through(waypoints, times))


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
    if plant.model == "gear_backlash" and not any(getattr(a, "rack_mass", 0.0) > 0 for a in variant.actuators):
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
        extra = {"backlash_true": gap.gap, "backlash_stiffness": gap.stiffness, "backlash_damping": gap.damping}
    return PlantOptions(mass_scale=options.mass_scale, friction_scale=options.friction_scale,
                        valve_scale=options.valve_scale, bulk_modulus_scale=options.bulk_modulus_scale,
                        stribeck_ratio=options.stribeck_ratio, substeps=options.substeps, **extra)  # fmt: skip


def _plant(spec, scenario: Scenario, variant: Variant):
    """The run's plant, with the probes its metrics read (wall force, compression, gear deflection)."""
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
    plant = arm_plant(variant, _plant_options(spec, scenario), model)
    probes = {}
    for k, (i, _) in getattr(plant, "racks", {}).items():
        j = plant.actuators[k].joint_index
        probes[f"gear_deflection.{plant.actuators[k].name}"] = lambda state, i=i, j=j: state[i] - state[j]
    return plant, probes


def _controller(spec, generated: Path, variant: Variant, scenario: Scenario, index: int, joints: list[str],
                measured: Variant, extra_sensors=(), companions: Mapping[str, Path] | None = None):  # fmt: skip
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
        if name not in known:
            raise scenario_error(scenario, ("controllers", index, "params", name),
                                 f"'{name}' is not a parameter of the composed controller "
                                 "(manifest.json lists them)")  # fmt: skip
        controller.set_param(name, value)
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
                             hydraulics.tank_pressure, extra_sensors)  # fmt: skip


def _backlash_off(controller, group: str) -> None:
    """The backlash inverse of P-II switched off: theta_bc fixed at [1, 0, 0] (no adaptation) and
    no jump gain c_k, which reduces the law to ``qdot_r = qdot_d + lambda (q_d - q)`` away from
    ``qdot_d = 0`` (tests/test_backlash.py)."""
    controller.set_param(group, [1.0, 0.0, 0.0])
    controller.set_param(f"{group}_adapt", 0.0)
    switch = controller.get_param(f"{group}_switch")
    switch[3] = 0.0
    controller.set_param(f"{group}_switch", switch)


def run_scenario(scenario: Scenario, variant: Variant, generated: Path, progress=None,
                 plant_variant: Variant | None = None,
                 companions: Mapping[str, Path] | None = None) -> ScenarioResult:  # fmt: skip
    """Every run of the scenario on the variant, with metrics and acceptance. ``plant_variant``
    (same joints and actuators, other values) is the simulated machine when it differs from
    the controller's ``variant`` (model mismatch); its supply and tank pressures are measured.
    ``companions``: run name -> generated folder of the controllers composed for it (linear)."""
    bound = bind(scenario, variant)
    plant_variant = plant_variant or variant
    if [link.joint.name for link in plant_variant.links] != bound.joints or [
        a.name for a in plant_variant.actuators
    ] != [a.name for a in variant.actuators]:
        raise ValueError(f"plant variant '{plant_variant.name}' has other joints or actuators than the "
                         f"controller's variant '{variant.name}'")  # fmt: skip
    sensors = scenario.plant.sensors
    sensor_options = SensorOptions(encoder_counts=sensors.encoder_counts,
                                   prismatic_resolution=sensors.prismatic_resolution, filter_hz=sensors.filter_hz,
                                   pressure_noise_std=sensors.pressure_noise_std)  # fmt: skip
    result = ScenarioResult(scenario.name, variant.name)
    runs = scenario.runs()
    duration = scenario.duration_s
    for i, spec in enumerate(runs):

        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(runs) * duration))

        plant, probes = _plant(spec, scenario, plant_variant)
        controller = _controller(spec, generated, variant, scenario, i, bound.joints, plant_variant,
                                 getattr(plant, "extra_sensors", ()), companions)  # fmt: skip
        outputs = _recorded_outputs(scenario, spec, controller) if isinstance(controller, VdcLoopController) else ()
        result.runs[spec.name] = run(plant, controller, bound.reference, duration, bound.q0, sensor_options,
                                     seed=sensors.seed + i, progress=report, probes=probes,
                                     outputs=outputs)  # fmt: skip
    for metric in scenario.metrics:
        if isinstance(metric, str) and metric == "backlash_true":
            result.metrics["backlash_true"] = _plant_options(runs[0], scenario).backlash_true
        elif isinstance(metric, str):
            for name, trace in result.runs.items():
                result.metrics.update(library.of_run(metric, name, trace))
        elif isinstance(metric, Ratio):
            result.metrics.update(library.ratio(result.metrics, metric.ratio, metric.of, metric.over, bound.joints))
        elif isinstance(metric, Worst):
            result.metrics.update(library.worst(result.metrics, metric.worst, metric.joints, metric.label))
        elif isinstance(metric, OnJoints):
            for name, trace in result.runs.items():
                values = library.of_run(metric.metric, name, trace)
                result.metrics.update({f"{metric.metric}.{name}.{j}": values[f"{metric.metric}.{name}.{j}"]
                                       for j in metric.joints})  # fmt: skip
        else:
            result.metrics.update(_window_metric(metric, scenario, variant, bound, result))
    _contact_series(scenario, result)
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
    segments = bound.reference.segments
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
                stem, label, shown = "gear_deflection", "rack minus joint angle, theta_m - q [mrad]", 1e3 * values
                line = f"{run_name}.{key.split('.', 1)[1]}" if len(gears) > 1 else run_name
            else:
                continue
            result.series.setdefault(stem, (label, {}))[1][line] = (trace.time, shown)
