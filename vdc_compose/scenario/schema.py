"""The scenario file format: what to command, on which plant, against which controllers,
measured how, and what must hold. A scenario names signals, joints and actuators, never a
variant, so it runs on every variant that has those names (checked when it is bound to one).

Units are SI (s, rad or m, Pa); metric names say their unit (``rmse_deg``).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, StrictBool, StrictFloat, StrictInt, Tag

from vdc_compose.scenario.contact_backlash import (
    PLANT_VALUES,
    WINDOW_METRIC_KEYS,
    ContactWall,
    ForceMetric,
    FreeSpaceError,
    GearBacklash,
    Learned,
    LinearBaseline,
    OnJoints,
    SteadyStateError,
)

Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=40)]
Real = StrictFloat | StrictInt
Positive = Annotated[Real, Field(gt=0)]
NonNegative = Annotated[Real, Field(ge=0)]


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Waypoint(Model):
    """A joint-space waypoint: the listed joints reach these values at ``t``; joints not
    listed keep the value of the previous waypoint (a hold when none is listed)."""

    t: NonNegative = Field(description="time the waypoint is reached [s]")
    q: dict[Name, Real] = Field(default_factory=dict, description="joint name -> position [rad or m]")


class JointWaypoints(Model):
    """Point-to-point moves between waypoints, at rest at every waypoint (quintic) or at
    constant speed (linear ramp); the last waypoint is held to the end."""

    interpolation: Literal["quintic", "linear"] = Field(
        "quintic", description="quintic: zero velocity and acceleration at every waypoint; linear: a ramp"
    )
    points: tuple[Waypoint, ...] = Field(min_length=1, description="waypoints in increasing time")


class References(Model):
    """What the controllers are asked to follow."""

    joint_waypoints: JointWaypoints = Field(description="joint-space references q_d, dq_d, ddq_d")


class PlantOptions(Model):
    """The plant's physical options (run-time data of the compiled plant); factors scale
    the variant's own values, so 1.0 is the nominal machine."""

    mass_scale: Positive = Field(1.0, description="link masses and inertias x this factor")
    friction_scale: Positive = Field(1.0, description="cylinder friction x this factor")
    valve_scale: Positive = Field(1.0, description="valve flow coefficients x this factor")
    bulk_modulus_scale: Positive = Field(1.0, description="oil bulk modulus x this factor")
    stribeck_ratio: Positive = Field(1.3, description="static over Coulomb friction")
    substeps: Annotated[StrictInt, Field(ge=1, le=200)] = Field(10, description="RK4 steps per 1 ms control period")


class SensorOptions(Model):
    """What the controller sees of the plant."""

    encoder_counts: Annotated[StrictInt, Field(ge=16)] = Field(16384, description="encoder counts per revolution")
    prismatic_resolution: Positive = Field(1e-5, description="position resolution of prismatic joints [m]")
    filter_hz: Positive = Field(24.0, description="second-order low-pass of velocities and pressures [Hz]")
    pressure_noise_std: NonNegative = Field(700.0, description="white pressure noise, standard deviation [Pa]")
    seed: StrictInt = Field(1, description="noise seed of the first run; run k uses seed + k")


class Plant(Model):
    """The simulated machine."""

    model: Literal["arm", "gear_backlash", "hsea"] = Field(
        "arm",
        description="arm: rigid-body dynamics of the variant with its hydraulics; gear_backlash: the arm "
        "with a true gap in every rack-and-pinion gear; hsea: the series elastic actuator rig (load, "
        "spring, piston) with a contact wall",
    )
    options: PlantOptions = PlantOptions()
    sensors: SensorOptions = SensorOptions()
    backlash: GearBacklash | None = Field(None, description="the gear gap (model gear_backlash; default 2.7 mrad)")
    wall: ContactWall | None = Field(None, description="the obstacle of the HSEA load (model hsea; default none)")


class Vdc(Model):
    """The composed VDC controller (the generated C), on the scenario's plant or a changed one."""

    kind: Literal["vdc"] = "vdc"
    name: Name
    adapt: StrictBool = Field(False, description="switch every adaptation group on")
    params: dict[str, Real | list[Real]] = Field(
        default_factory=dict, description="run-time parameters set by manifest name, e.g. references.lambda_lift"
    )
    plant: PlantOptions | None = Field(
        None, description="plant options of this run (model mismatch); default: the scenario's"
    )
    backlash_inverse: StrictBool = Field(
        True,
        description="false: every backlash inverse switched off (theta_bc held at [1, 0, 0], no adaptation, "
        "no jump gain c_k): the law reduces to the joint-space one",
    )


class ProportionalBaseline(Model):
    """Independent joint P control of the valves, u = sat(k_p (q_d - q)), the usual baseline
    of the reference work's experiments."""

    kind: Literal["p_baseline"] = "p_baseline"
    name: Name
    gains: dict[Name, Positive] = Field(default_factory=dict, description="k_p per joint [1/rad or 1/m]")
    default_gain: Positive = Field(5.0, description="k_p of the joints not listed in gains")
    plant: PlantOptions | None = None


def _controller_tag(value) -> str | None:
    if isinstance(value, str):
        return "controller-name"
    kind = value.get("kind") if isinstance(value, dict) else getattr(value, "kind", None)
    return kind if kind in ("vdc", "p_baseline", "linear") else None


Controller = Annotated[
    Annotated[Name, Tag("controller-name")]
    | Annotated[Vdc, Tag("vdc")]
    | Annotated[ProportionalBaseline, Tag("p_baseline")]
    | Annotated[LinearBaseline, Tag("linear")],
    Discriminator(
        _controller_tag,
        custom_error_type="unknown_controller",
        custom_error_message="a controller is 'vdc', 'p_baseline' or a mapping with kind: vdc, p_baseline "
        "or linear and a name",
    ),
]
SHORTHANDS = {"vdc": {"kind": "vdc", "name": "vdc"}, "p_baseline": {"kind": "p_baseline", "name": "p_baseline"}}

METRICS = {
    "rmse_deg": "root-mean-square tracking error per joint [deg, or mm for prismatic joints]",
    "max_error_deg": "largest tracking error per joint [deg, or mm]",
    "valve_saturation_s": "time each valve command spends at its limit (|u| >= 0.999) [s]",
    **PLANT_VALUES,
}


class Ratio(Model):
    """A metric of one run divided by the same metric of another, per joint."""

    ratio: Name = Field(
        description="the metric compared: rmse_deg, max_error_deg (per joint) or the label of a metric of one "
        "value per run (steady_state_error, force)"
    )
    of: Name = Field(description="the run in the numerator")
    over: Name = Field(description="the run in the denominator")


class Worst(Model):
    """The largest value of a per-joint metric over the listed joints (e.g. the wrist's)."""

    worst: str = Field(description="metric key prefix, e.g. ratio.vdc_over_baseline")
    joints: tuple[Name, ...] = Field(min_length=1)
    label: Name = Field(description="suffix of the result: <worst>.<label>")


def _metric_tag(value) -> str | None:
    if isinstance(value, str):
        return "metric-name"
    if isinstance(value, Ratio | Worst):  # a validated model, when the scenario is dumped
        return "metric-ratio" if isinstance(value, Ratio) else "metric-worst"
    if isinstance(value, SteadyStateError | ForceMetric | FreeSpaceError | Learned | OnJoints):
        return next(tag for key, tag in WINDOW_METRIC_KEYS.items() if hasattr(value, key))
    keys = set(value) if isinstance(value, dict) else set()
    for key, tag in WINDOW_METRIC_KEYS.items():
        if key in keys:
            return tag
    return "metric-ratio" if "ratio" in keys else ("metric-worst" if "worst" in keys else None)


Metric = Annotated[
    Annotated[Literal["rmse_deg", "max_error_deg", "valve_saturation_s", "backlash_true"], Tag("metric-name")]
    | Annotated[Ratio, Tag("metric-ratio")]
    | Annotated[Worst, Tag("metric-worst")]
    | Annotated[SteadyStateError, Tag("metric-steady-state")]
    | Annotated[ForceMetric, Tag("metric-force")]
    | Annotated[FreeSpaceError, Tag("metric-free-space")]
    | Annotated[Learned, Tag("metric-learned")]
    | Annotated[OnJoints, Tag("metric-on-joints")],
    Discriminator(
        _metric_tag,
        custom_error_type="unknown_metric",
        custom_error_message="a metric is a library name (rmse_deg, max_error_deg, valve_saturation_s, "
        "backlash_true) or a mapping with ratio:, worst:, metric: (with joints:), steady_state_error:, force:, "
        "free_space_error: or learned:",
    ),
]


class Scenario(Model):
    """One closed-loop experiment: references, plant, the controllers compared, metrics and
    acceptance expressions."""

    name: Name = Field(description="the scenario's name: summary.json, golden traces, --scenario NAME")
    description: str = Field("", description="one line for people")
    duration_s: Positive = Field(description="simulated time per run [s]")
    initial_q: dict[Name, Real] = Field(
        default_factory=dict,
        description="start position per joint [rad or m]; default: the first waypoint, other joints 0 (inside limits)",
    )
    references: References
    plant: Plant = Plant()
    controllers: tuple[Controller, ...] = Field(
        min_length=1, description="runs, in order: 'vdc', 'p_baseline' or a mapping with kind and name"
    )
    metrics: tuple[Metric, ...] = Field(min_length=1, description="metrics from the library, per run and joint")
    acceptance: tuple[str, ...] = Field(
        (),
        description="expressions over metrics that must hold, "
        "e.g. 'vdc.rmse_deg.lift < 0.5 * p_baseline.rmse_deg.lift'",
    )
    notes: tuple[str, ...] = Field((), description="lines copied into the result")

    def runs(self) -> list[Vdc | ProportionalBaseline | LinearBaseline]:
        """The controllers with shorthands expanded ('vdc', 'p_baseline')."""
        kinds = {"vdc": Vdc, "p_baseline": ProportionalBaseline}
        return [kinds[c](**SHORTHANDS[c]) if isinstance(c, str) else c for c in self.controllers]
