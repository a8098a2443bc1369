"""Load a scenario file: the variant loader's YAML reading (includes, line tracking), the
scenario schema, then the checks a schema cannot state, each naming file, line and field."""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from vdc_compose.package_data import scenarios_dir
from vdc_compose.scenario import expressions
from vdc_compose.scenario.contact_backlash import ForceMetric, Learned, SteadyStateError
from vdc_compose.scenario.schema import SHORTHANDS, Ratio, Scenario, Settling, Speedup
from vdc_compose.variant.loader import (
    Location,
    SourceMap,
    VariantError,
    _describe_pydantic_error,
    first_problem,
    format_path,
    read_located,
)


class ScenarioError(VariantError):
    """A mistake in a scenario file, or a scenario that does not fit the variant it runs on."""


def shipped_scenarios() -> dict[str, Path]:
    """Name -> file of the scenarios shipped in ``scenarios/``."""
    return {path.stem: path for path in sorted(scenarios_dir().glob("*.yaml"))}


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file; raise ScenarioError naming file, line and field."""
    data, source = read_located(path, "scenario", ScenarioError)
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        first, others = first_problem(exc)
        loc = tuple(part for part in first["loc"] if not (isinstance(part, str) and ("-" in part or "[" in part)))
        loc = tuple(part for part in loc
                    if part not in ("vdc", "p_baseline", "p_tip_baseline", "linear") or loc[:1] != ("controllers",))
        more = f" ({len(others)} more problem(s) after this one)" if others else ""
        text = _describe_pydantic_error(first, Scenario.model_json_schema(), loc) + more
        raise ScenarioError(source.locate(loc), format_path(loc), text) from None
    _check(scenario, source)
    scenario.__dict__["_source"] = source
    return scenario


def scenario_error(scenario: Scenario, path: tuple, message: str) -> ScenarioError:
    """A ScenarioError at ``path`` of a loaded scenario (used when it is bound to a variant)."""
    source = scenario.__dict__.get("_source")
    location = source.locate(path) if source else Location(Path("<memory>"), 1)
    return ScenarioError(location, format_path(path), message)


def _check(scenario: Scenario, source: SourceMap) -> None:
    def fail(path: tuple, message: str):
        raise ScenarioError(source.locate(path), format_path(path), message)

    references = scenario.references
    if (references.joint_waypoints is None) == (references.tcp_waypoints is None):
        fail(("references",), "give either joint_waypoints or tcp_waypoints (one of them)")
    waypoints = references.joint_waypoints or references.tcp_waypoints
    key = "joint_waypoints" if references.joint_waypoints is not None else "tcp_waypoints"
    points = waypoints.points
    for k in range(1, len(points)):
        if not points[k].t > points[k - 1].t:
            fail(("references", key, "points", k, "t"),
                 f"waypoint {k} at t = {points[k].t} s does not come after waypoint {k - 1} at "
                 f"t = {points[k - 1].t} s; waypoints must be in increasing time")  # fmt: skip
    if points[-1].t > scenario.duration_s:
        fail(("references", key, "points", len(points) - 1, "t"),
             f"the last waypoint (t = {points[-1].t} s) comes after the end of the run "
             f"(duration_s = {scenario.duration_s} s)")  # fmt: skip
    if references.tcp_waypoints is not None and references.tcp_waypoints.solve:
        spec = references.tcp_waypoints
        moved = set(spec.axes) or {axis for point in points for axis in point.p}
        if len(moved) != len(spec.solve):
            fail(("references", "tcp_waypoints", "solve"),
                 f"{len(spec.solve)} joint(s) to solve for {len(moved)} TCP coordinate(s) "
                 f"({', '.join(sorted(moved))}); inverse kinematics needs as many joints as coordinates "
                 "(axes: lists the coordinates it matches)")  # fmt: skip
    if scenario.initial_tcp is not None and len(scenario.initial_tcp.p) != len(scenario.initial_tcp.solve):
        fail(("initial_tcp", "solve"), f"{len(scenario.initial_tcp.solve)} joint(s) to solve for "
             f"{len(scenario.initial_tcp.p)} TCP coordinate(s); give as many joints as coordinates")  # fmt: skip
    names = []
    for i, controller in enumerate(scenario.controllers):
        if isinstance(controller, str) and controller not in SHORTHANDS:
            fail(("controllers", i), f"'{controller}' is not a built-in controller ({', '.join(SHORTHANDS)}); "
                 "give a mapping with kind and name")  # fmt: skip
        name = controller if isinstance(controller, str) else controller.name
        if name in names:
            fail(("controllers", i), f"a second run named '{name}'; run names must differ")
        names.append(name)
    settles = any(isinstance(metric, Settling) for metric in scenario.metrics)
    for i, metric in enumerate(scenario.metrics):
        if isinstance(metric, str) and metric.startswith("tcp_error") and references.tcp_waypoints is None:
            fail(("metrics", i), f"{metric} measures the TCP against tcp_waypoints, which this scenario lacks")
        if isinstance(metric, Speedup) and not settles:
            fail(("metrics", i), "a speedup compares settling times: list a settling_time metric too")
        if isinstance(metric, Ratio | Speedup):
            for field in ("of", "over"):
                if getattr(metric, field) not in names:
                    fail(("metrics", i, field), f"'{getattr(metric, field)}' is not a run of this scenario "
                         f"(runs: {', '.join(names)})")  # fmt: skip
        if isinstance(metric, Learned) and metric.run not in names:
            fail(("metrics", i, "run"), f"'{metric.run}' is not a run of this scenario (runs: {', '.join(names)})")
    _check_ratios(scenario, fail)
    _check_plant(scenario, fail)
    _check_payload(scenario, fail)
    for i, text in enumerate(scenario.acceptance):
        try:
            expressions.parse(text)
        except expressions.ExpressionError as error:
            fail(("acceptance", i), str(error))


def _check_ratios(scenario: Scenario, fail) -> None:
    """A ratio compares a per-joint library metric or a one-value-per-run metric of this file."""
    scalars = set()
    for metric in scenario.metrics:
        if isinstance(metric, SteadyStateError):
            scalars |= {metric.label} if metric.label else {"steady_state_error_deg", "steady_state_error_mm"}
        elif isinstance(metric, ForceMetric):
            scalars.add(metric.label or f"{metric.statistic}_{metric.force}_force_n")
    known = {"rmse_deg", "max_error_deg", "tcp_error_rms_mm", "tcp_error_max_mm", *scalars}
    written: dict[tuple[str, str], int] = {}  # (of, over) -> the ratio that writes ratio.<of>_over_<over>
    for i, metric in enumerate(scenario.metrics):
        if isinstance(metric, Ratio) and metric.ratio not in known:
            fail(("metrics", i, "ratio"), f"'{metric.ratio}' is not a metric a ratio can compare here "
                 f"({', '.join(sorted(known))})")  # fmt: skip
        if isinstance(metric, Ratio):
            first = written.setdefault((metric.of, metric.over), i)
            if first != i:
                fail(("metrics", i), f"a second ratio of '{metric.of}' over '{metric.over}' (metrics[{first}] is "
                     f"the first): both would be written as ratio.{metric.of}_over_{metric.over}; compare "
                     f"{metric.ratio} in an acceptance expression instead")  # fmt: skip


def _check_plant(scenario: Scenario, fail) -> None:
    """The gear gap belongs to the gear_backlash plant, the wall to the hsea plant."""
    plant = scenario.plant
    if plant.backlash is not None and plant.model != "gear_backlash":
        fail(("plant", "backlash"), f"a gear gap needs plant model gear_backlash, not {plant.model}")
    if plant.wall is not None and plant.model != "hsea":
        fail(("plant", "wall"), f"a contact wall needs plant model hsea, not {plant.model}")
    if "backlash_true" in scenario.metrics and plant.model != "gear_backlash":
        fail(("metrics", scenario.metrics.index("backlash_true")), "backlash_true is the gap of the "
             f"gear_backlash plant; this scenario's plant is {plant.model}")  # fmt: skip


def _check_payload(scenario: Scenario, fail) -> None:
    """Payload events inside the run, in increasing time."""
    if scenario.payload is None:
        return
    events = scenario.payload.events
    for k, event in enumerate(events):
        if event.t_s >= scenario.duration_s:
            fail(("payload", "events", k, "t_s"), f"payload event {k} at t_s = {event.t_s} s is not inside the run "
                 f"(duration_s = {scenario.duration_s} s)")  # fmt: skip
        if k and not event.t_s > events[k - 1].t_s:
            fail(("payload", "events", k, "t_s"), f"payload event {k} at t_s = {event.t_s} s does not come after "
                 f"event {k - 1} at t_s = {events[k - 1].t_s} s; events must be in increasing time")  # fmt: skip
    if scenario.plant.model == "hsea":
        fail(("payload",), "a payload rides at the TCP of an arm; the hsea plant (a 1-DOF rig) has none: use plant "
             "model arm, platform or gear_backlash")  # fmt: skip
