"""Run a scenario file on a variant: bind its names to the variant's joints, build the
references, one plant and one controller per run, close the loop, compute the metrics and
evaluate the acceptance expressions. Nothing here names a variant."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vdc_compose.scenario import expressions
from vdc_compose.scenario.loader import scenario_error
from vdc_compose.scenario.schema import ProportionalBaseline, Ratio, Scenario, Worst
from vdc_compose.sim import metrics as library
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


def _plant_options(spec, scenario: Scenario) -> PlantOptions:
    options = spec.plant or scenario.plant.options
    return PlantOptions(mass_scale=options.mass_scale, friction_scale=options.friction_scale,
                        valve_scale=options.valve_scale, bulk_modulus_scale=options.bulk_modulus_scale,
                        stribeck_ratio=options.stribeck_ratio, substeps=options.substeps)  # fmt: skip


def _controller(spec, generated: Path, variant: Variant, scenario: Scenario, index: int, joints: list[str],
                measured: Variant):  # fmt: skip
    if isinstance(spec, ProportionalBaseline):
        joint_of = [joints.index(a.joint) for a in variant.actuators]
        gains = [spec.gains.get(a.joint, spec.default_gain) for a in variant.actuators]
        return ProportionalController(gains, joint_of)
    from vdc_compose import Controller

    controller = Controller(generated)
    known = {p["name"] for p in controller.manifest["parameters"]}
    for name, value in spec.params.items():
        if name not in known:
            raise scenario_error(scenario, ("controllers", index, "params", name),
                                 f"'{name}' is not a parameter of the composed controller "
                                 "(manifest.json lists them)")  # fmt: skip
        controller.set_param(name, value)
    if spec.adapt:
        for p in controller.manifest["parameters"]:
            if p["field"].endswith("_adapt"):
                controller.set_param(p["name"], 1.0)
    if controller.reset() != 0:
        raise scenario_error(scenario, ("controllers", index), "the composed controller refused these parameters")
    hydraulics = measured.hydraulics  # p_s and p_t are sensors: they read the plant's pressures
    return VdcLoopController(controller, joints, [a.name for a in variant.actuators], hydraulics.supply_pressure,
                             hydraulics.tank_pressure)  # fmt: skip


def run_scenario(scenario: Scenario, variant: Variant, generated: Path, progress=None,
                 plant_variant: Variant | None = None) -> ScenarioResult:  # fmt: skip
    """Every run of the scenario on the variant, with metrics and acceptance. ``plant_variant``
    (same joints and actuators, other values) is the simulated machine when it differs from
    the controller's ``variant`` (model mismatch); its supply and tank pressures are measured."""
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

        plant = arm_plant(plant_variant, _plant_options(spec, scenario), scenario.plant.model)
        controller = _controller(spec, generated, variant, scenario, i, bound.joints, plant_variant)
        result.runs[spec.name] = run(plant, controller, bound.reference, duration, bound.q0, sensor_options,
                                     seed=sensors.seed + i, progress=report)  # fmt: skip
    for metric in scenario.metrics:
        if isinstance(metric, str):
            for name, trace in result.runs.items():
                result.metrics.update(library.of_run(metric, name, trace))
        elif isinstance(metric, Ratio):
            result.metrics.update(library.ratio(result.metrics, metric.ratio, metric.of, metric.over, bound.joints))
        elif isinstance(metric, Worst):
            result.metrics.update(library.worst(result.metrics, metric.worst, metric.joints, metric.label))
    result.notes.extend(scenario.notes)
    for i, text in enumerate(scenario.acceptance):
        try:
            result.acceptance[text] = expressions.evaluate(text, result.metrics)
        except expressions.ExpressionError as error:
            raise scenario_error(scenario, ("acceptance", i), str(error)) from None
    return result
