"""The scenario file format: what to command, on which plant, against which controllers,
measured how, and what must hold. A scenario names signals, joints and actuators, never a
variant, so it runs on every variant that has those names (checked when it is bound to one).

Units are SI (s, rad or m, Pa); metric names say their unit (``rmse_deg``).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    StrictBool,
    StrictInt,
    Tag,
)

from vdc_compose.scenario.contact_backlash import (  # Real: every number of a scenario file is finite
    PLANT_VALUES,
    WINDOW_METRIC_KEYS,
    ContactWall,
    ForceMetric,
    FreeSpaceError,
    GearBacklash,
    Learned,
    LinearBaseline,
    Name,
    NonNegative,
    OnJoints,
    Positive,
    Real,
    SteadyStateError,
)

# An hour at a 1 kHz control rate is 3.6 million samples of every traced signal per run.
MAX_DURATION_S = 3600.0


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


Axis = Literal["x", "y", "z"]


class TcpWaypoint(Model):
    """A TCP waypoint: the listed coordinates reach these values at ``t``; coordinates not
    listed keep the value of the previous waypoint (a hold when none is listed)."""

    t: NonNegative = Field(description="time the waypoint is reached [s]")
    p: dict[Axis, Real] = Field(default_factory=dict, description="TCP position x, y, z [m]")


class TcpWaypoints(Model):
    """Point-to-point moves of the tool-centre point (in the base frame, or in the inertial
    frame on a moving platform). A controller with Cartesian references (``x_d.tcp.*``) gets
    them as they are; a joint-space controller gets the joint positions that inverse
    kinematics finds for every waypoint (the ``solve`` joints move, the others hold)."""

    interpolation: Literal["quintic", "linear"] = Field("quintic", description="as for joint waypoints")
    relative: StrictBool = Field(
        False, description="positions are offsets from the TCP at the start pose (t = 0), not absolute"
    )
    solve: tuple[Name, ...] = Field(
        (), description="joints inverse kinematics moves for a joint-space controller, as many as axes"
    )
    axes: tuple[Axis, ...] = Field(
        (), description="TCP coordinates inverse kinematics matches (the others are free); default: those moved"
    )
    points: tuple[TcpWaypoint, ...] = Field(min_length=1, description="waypoints in increasing time")


class Sine(Model):
    """A sine added to one joint's reference: ``amplitude sin(2 pi f (t - start_s))`` from ``start_s``."""

    joint: Name = Field(description="the joint whose reference the sine adds to")
    amplitude: Real = Field(description="[rad or m]")
    frequency_hz: Positive
    start_s: NonNegative = Field(0.0, description="time the sine starts [s]")


class References(Model):
    """What the controllers are asked to follow: joint waypoints or TCP waypoints (one of
    them), and sines on top of the joint references."""

    joint_waypoints: JointWaypoints | None = Field(None, description="joint-space references q_d, dq_d, ddq_d")
    tcp_waypoints: TcpWaypoints | None = Field(None, description="TCP references x_d, dx_d, ddx_d")
    sines: tuple[Sine, ...] = Field((), description="sines added to joint references")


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


class PlatformMotion(Model):
    """Prescribed platform motion (a ship or a floating pontoon): sinusoidal roll, pitch and
    heave of the base in the inertial frame. The IMU signals the controller gets
    (``v_base.*``, ``dv_base.*``, ``pose_base.*``) are exact."""

    roll_deg: NonNegative = Field(3.0, description="roll amplitude [deg]")
    roll_hz: Positive = Field(0.3, description="roll frequency [Hz]")
    pitch_deg: NonNegative = Field(2.0, description="pitch amplitude [deg]")
    pitch_hz: Positive = Field(0.2, description="pitch frequency [Hz]")
    heave_m: NonNegative = Field(0.05, description="heave amplitude [m]")
    heave_hz: Positive = Field(0.5, description="heave frequency [Hz]")


class FrictionValues(Model):
    """Piston friction of one actuator in the plant (the controller keeps the variant's)."""

    coulomb_positive: NonNegative | None = Field(None, description="F_Cp [N]")
    coulomb_negative: NonNegative | None = Field(None, description="F_Cn [N]")
    viscous_positive: NonNegative | None = Field(None, description="b_p [N s/m]")
    viscous_negative: NonNegative | None = Field(None, description="b_n [N s/m]")


class ValveDynamics(Model):
    """Spool dynamics of the plant's valves (second order), for every actuator."""

    natural_frequency: Positive | None = Field(None, description="[Hz]; default: the variant's")
    damping: Positive | None = Field(None, description="damping ratio; default: the variant's")


class Machine(Model):
    """Values of the simulated machine that differ from the variant's (the controller keeps
    the variant's): supply pressure, valve dynamics, friction per actuator. The supply and
    tank pressure sensors read the plant's values."""

    supply_pressure: Positive | None = Field(None, description="p_s of the plant [Pa]")
    valves: ValveDynamics = ValveDynamics()
    friction: dict[Name, FrictionValues] = Field(default_factory=dict, description="actuator name -> friction")


class Plant(Model):
    """The simulated machine."""

    model: Literal["arm", "platform", "gear_backlash", "hsea"] = Field(
        "arm",
        description="arm: rigid-body dynamics of the variant with its hydraulics; platform: the arm on a "
        "moving base (platform_motion); gear_backlash: the arm with a true gap in every rack-and-pinion "
        "gear (or in the gears of the joints backlash.joints names); hsea: the series elastic actuator rig "
        "(load, spring, piston) with a contact wall",
    )
    options: PlantOptions = PlantOptions()
    sensors: SensorOptions = SensorOptions()
    platform_motion: PlatformMotion = Field(PlatformMotion(), description="base motion of the platform model")
    machine: Machine = Machine()
    backlash: GearBacklash | None = Field(None, description="the gear gap (model gear_backlash; default 2.7 mrad)")
    wall: ContactWall | None = Field(None, description="the obstacle of the HSEA load (model hsea; default none)")


class Vdc(Model):
    """The composed VDC controller (the generated C), on the scenario's plant or a changed one."""

    kind: Literal["vdc"] = "vdc"
    name: Name
    adapt: StrictBool = Field(False, description="switch every adaptation group on")
    params: dict[str, Real | list[Real] | str] = Field(
        default_factory=dict,
        description="run-time parameters set by manifest name, e.g. references.lambda_lift: 8.0; a name as "
        "value copies that parameter's default (references.tcp_sway_gain: references.tcp_gain)",
    )
    plant: PlantOptions | None = Field(
        None, description="plant options of this run (model mismatch); default: the scenario's"
    )
    base_motion: Literal["measured", "ignored"] = Field(
        "measured", description="ignored: the controller is told the base is still (v_base, dv_base, pose_base = 0)"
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


class TipBaseline(Model):
    """P-I's baseline: proportional control of the arm tip (the pivot of the passive chain, or
    the TCP), blind to the sway; the tip error goes to the actuated joints by the weighted
    pseudo-inverse (P-I eqs. 27-29) and to each valve by u = sat(k_p e_q). Follows TCP waypoints."""

    kind: Literal["p_tip_baseline"] = "p_tip_baseline"
    name: Name
    gains: dict[Name, Positive] = Field(default_factory=dict, description="k_p per joint [1/rad or 1/m]")
    default_gain: Positive = Field(5.0, description="k_p of the joints not listed in gains")
    plant: PlantOptions | None = None


CONTROLLER_KINDS = ("vdc", "p_baseline", "p_tip_baseline", "linear")


def _controller_tag(value) -> str | None:
    if isinstance(value, str):
        return "controller-name"
    kind = value.get("kind") if isinstance(value, dict) else getattr(value, "kind", None)
    return kind if kind in CONTROLLER_KINDS else None


Controller = Annotated[
    Annotated[Name, Tag("controller-name")]
    | Annotated[Vdc, Tag("vdc")]
    | Annotated[ProportionalBaseline, Tag("p_baseline")]
    | Annotated[TipBaseline, Tag("p_tip_baseline")]
    | Annotated[LinearBaseline, Tag("linear")],
    Discriminator(
        _controller_tag,
        custom_error_type="unknown_controller",
        custom_error_message="a controller is 'vdc', 'p_baseline' or a mapping with kind (vdc, p_baseline, "
        "p_tip_baseline, linear) and a name",
    ),
]
SHORTHANDS = {"vdc": {"kind": "vdc", "name": "vdc"}, "p_baseline": {"kind": "p_baseline", "name": "p_baseline"}}

METRICS = {
    "rmse_deg": "root-mean-square tracking error per joint [deg, or mm for prismatic joints]",
    "max_error_deg": "largest tracking error per joint [deg, or mm]",
    "valve_saturation_s": "time each valve command spends at its limit (|u| >= 0.999) [s]",
    "valve_peak": "largest |u| of each valve command [1 = the whole command range]",
    "tcp_error_rms_mm": "root-mean-square distance of the TCP from its reference (tcp_waypoints) [mm]",
    "tcp_error_max_mm": "largest distance of the TCP from its reference (tcp_waypoints) [mm]",
    "sway_peak_deg": "largest swing of the passive joints away from their start [deg]",
    **PLANT_VALUES,
}
LIBRARY = Literal["rmse_deg", "max_error_deg", "valve_saturation_s", "valve_peak", "tcp_error_rms_mm",
                  "tcp_error_max_mm", "sway_peak_deg", "backlash_true"]  # fmt: skip


class Ratio(Model):
    """A metric of one run divided by the same metric of another (per joint for per-joint metrics)."""

    ratio: Name = Field(
        description="the metric compared: rmse_deg, max_error_deg (per joint), tcp_error_rms_mm, tcp_error_max_mm "
        "or the label of a metric of one value per run (steady_state_error, force)"
    )
    of: Name = Field(description="the run in the numerator")
    over: Name = Field(description="the run in the denominator")


class Worst(Model):
    """The largest value of a per-joint metric over the listed joints (e.g. the wrist's)."""

    worst: str = Field(description="metric key prefix, e.g. ratio.vdc_over_baseline")
    joints: tuple[Name, ...] = Field(min_length=1)
    label: Name = Field(description="suffix of the result: <worst>.<label>")


class Settling(Model):
    """Settling time as P-I defines it: from the start of the reference's move until the signal
    stays within ``threshold`` x the step around its final reference value, and the overshoot
    past that value. ``settling_time_s.<run>`` and ``overshoot_m.<run>`` for a TCP coordinate,
    ``settling_time_s.<run>.<joint>`` and ``overshoot_deg.<run>.<joint>`` for a joint; a run that
    never settles has settling time null."""

    settling_time: str = Field(
        pattern=r"^(tcp\.[xyz]|[a-z][a-z0-9_]*)$", description="tcp.x, tcp.y, tcp.z or a joint name"
    )
    threshold: Annotated[Real, Field(gt=0, lt=1)] = Field(0.02, description="band as a fraction of the step")


class Speedup(Model):
    """``speedup`` = settling time of ``over`` / that of ``of``. When ``over`` never settles the
    time it had is taken (``speedup_is_lower_bound`` = 1); 0 when ``of`` never settles."""

    speedup: Literal["settling_time_s"] = Field(description="the metric compared")
    of: Name = Field(description="the faster run (denominator)")
    over: Name = Field(description="the run compared against (numerator)")


_METRIC_TAGS = {"ratio": "metric-ratio", "worst": "metric-worst", "settling_time": "metric-settling",
                "speedup": "metric-speedup"}  # fmt: skip
_METRIC_MODELS = {"metric-ratio": Ratio, "metric-worst": Worst, "metric-settling": Settling,
                  "metric-speedup": Speedup, "metric-steady-state": SteadyStateError, "metric-force": ForceMetric,
                  "metric-free-space": FreeSpaceError, "metric-learned": Learned,
                  "metric-on-joints": OnJoints}  # fmt: skip
_METRIC_TAGS.update(WINDOW_METRIC_KEYS)


def _metric_tag(value) -> str | None:
    if isinstance(value, str):
        return "metric-name"
    for tag, model in _METRIC_MODELS.items():  # a validated model, when the scenario is dumped
        if isinstance(value, model):
            return tag
    keys = set(value) if isinstance(value, dict) else set()
    return next((tag for key, tag in _METRIC_TAGS.items() if key in keys), None)


Metric = Annotated[
    Annotated[LIBRARY, Tag("metric-name")]
    | Annotated[Ratio, Tag("metric-ratio")]
    | Annotated[Worst, Tag("metric-worst")]
    | Annotated[Settling, Tag("metric-settling")]
    | Annotated[Speedup, Tag("metric-speedup")]
    | Annotated[SteadyStateError, Tag("metric-steady-state")]
    | Annotated[ForceMetric, Tag("metric-force")]
    | Annotated[FreeSpaceError, Tag("metric-free-space")]
    | Annotated[Learned, Tag("metric-learned")]
    | Annotated[OnJoints, Tag("metric-on-joints")],
    Discriminator(
        _metric_tag,
        custom_error_type="unknown_metric",
        custom_error_message=f"a metric is a library name ({', '.join(METRICS)}) or a mapping with ratio:, "
        "worst:, settling_time:, speedup:, metric: (with joints:), steady_state_error:, force:, "
        "free_space_error: or learned:",
    ),
]


class TcpPoint(Model):
    """The tool-centre point: a point fixed in a link (or the tool object)."""

    link: Name = Field(description="link or tool that carries the TCP")
    offset: tuple[Real, Real, Real] = Field((0.0, 0.0, 0.0), description="TCP in that link's frame [m]")


class InitialTcp(Model):
    """A start pose found by inverse kinematics: the ``solve`` joints move (from ``initial_q``)
    until the TCP is at the listed coordinates; passive joints hang at rest."""

    p: dict[Axis, Real] = Field(min_length=1, description="TCP coordinates to reach [m], base frame")
    solve: tuple[Name, ...] = Field(min_length=1, description="joints moved, as many as coordinates listed")


class PayloadEvent(Model):
    """From ``t_s`` on, the payload is a point mass of ``mass_kg`` (0: dropped) at ``offset_m``
    from the TCP; the plant changes between two control periods, the controllers are not told."""

    t_s: NonNegative = Field(description="time of the change [s]; 0 is a load from the start")
    mass_kg: NonNegative = Field(description="payload mass from t_s on [kg]; 0 drops it")
    offset_m: tuple[Real, Real, Real] = Field(
        (0.0, 0.0, 0.0), description="centre of mass of the payload from the TCP, in the TCP link's frame [m]"
    )


class Payload(Model):
    """A payload picked up or dropped at given times: a point mass rigidly attached at the TCP
    (the scenario's tcp:, else the variant's Cartesian reference TCP, else its tool frame)."""

    at: Literal["tcp"] = Field("tcp", description="where the payload is carried: the TCP")
    events: tuple[PayloadEvent, ...] = Field(min_length=1, description="changes of the payload, in increasing time")


class Scenario(Model):
    """One closed-loop experiment: references, plant, the controllers compared, metrics and
    acceptance expressions."""

    name: Name = Field(description="the scenario's name: summary.json, golden traces, --scenario NAME")
    description: str = Field("", description="one line for people")
    duration_s: Annotated[Real, Field(gt=0, le=MAX_DURATION_S)] = Field(
        description=f"simulated time per run [s], at most {MAX_DURATION_S:g}")
    initial_q: dict[Name, Real] = Field(
        default_factory=dict,
        description="start position per joint [rad or m]; default: the first waypoint, other joints 0 (inside limits)",
    )
    references: References
    plant: Plant = Plant()
    tcp: TcpPoint | None = Field(
        None, description="the TCP of tcp_waypoints and the TCP metrics; default: the variant's Cartesian reference TCP"
    )
    initial_tcp: InitialTcp | None = Field(None, description="start pose by inverse kinematics of the TCP")
    payload: Payload | None = Field(
        None, description="a payload at the TCP picked up or dropped at given times (the plant's, not the model's)"
    )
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

    def runs(self) -> list[Vdc | ProportionalBaseline | TipBaseline | LinearBaseline]:
        """The controllers with shorthands expanded ('vdc', 'p_baseline')."""
        kinds = {"vdc": Vdc, "p_baseline": ProportionalBaseline}
        return [kinds[c](**SHORTHANDS[c]) if isinstance(c, str) else c for c in self.controllers]
