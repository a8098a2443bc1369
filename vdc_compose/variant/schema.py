"""The parts of the variant format: immutable pydantic models, SI units throughout.

The kind-independent parts: joints, inertials, cylinders, valves, friction, adaptation groups, hydraulics
and the control loop. Each kind's own model is in its module under ``kinds/``; the ``Variant``
and its kind unions (built from the kind registry) are in ``format.py``.
Field descriptions carry the unit in brackets; they end up in the JSON Schema printed by
``vdc-compose schema``.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator, model_validator

from vdc_compose.variant.plausible import BAR, CM, GRAMS, LITRES_PER_MINUTE, MM, MPA, TONNES, PlausibleRange

NAME_PATTERN = r"^[a-z][a-z0-9_]*$"
Name = Annotated[
    str,
    Field(
        pattern=NAME_PATTERN,
        max_length=40,
        description="identifier: lower case letters, digits and '_', starting with a letter; "
        "used verbatim in signal names and C identifiers",
    ),
]
# Numbers are strict: YAML `true` or "180" is refused instead of read as 1.0 or 180.0.
Real = Annotated[float, Strict()]
Flag = Annotated[bool, Strict()]
Vec3 = Annotated[tuple[Real, Real, Real], Field(description="3-vector")]
Positive = Annotated[float, Strict(), Field(gt=0)]
NonNegative = Annotated[float, Strict(), Field(ge=0)]


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _finite_vector(values: tuple[float, ...], what: str) -> tuple[float, ...]:
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{what} must be finite")
    return values


class Origin(Model):
    """Fixed placement of a joint frame in its parent's frame (URDF convention)."""

    xyz: Annotated[Vec3, PlausibleRange(0.0, 50.0, "m", (MM, CM), measure="norm")] = Field(
        (0.0, 0.0, 0.0), description="translation in the parent frame [m]"
    )
    rpy: Vec3 = Field((0.0, 0.0, 0.0), description="roll, pitch, yaw about fixed x, y, z [rad]")


class Limits(Model):
    """Joint position, velocity and effort limits (URDF convention)."""

    lower: Real = Field(description="lower joint limit [rad or m]")
    upper: Real = Field(description="upper joint limit [rad or m]")
    velocity: Positive = Field(1.0, description="velocity limit [rad/s or m/s]")
    effort: Positive = Field(1.0e6, description="effort limit [N m or N]")

    @model_validator(mode="after")
    def _ordered(self) -> Limits:
        if not self.lower < self.upper:
            raise ValueError(f"lower ({self.lower}) must be below upper ({self.upper})")
        return self


class Joint(Model):
    """The joint that connects a link to its parent; its frame is the link's body frame."""

    name: Name
    type: Literal["revolute", "prismatic"] = Field(description="revolute (angle in rad) or prismatic (travel in m)")
    axis: Vec3 = Field((0.0, 0.0, 1.0), description="unit axis in the joint frame")
    origin: Origin = Origin()
    limits: Limits
    passive: Flag = Field(False, description="unactuated joint (no actuator may drive it)")
    friction: NonNegative = Field(
        0.0, description="viscous friction of a passive joint [N m s/rad or N s/m] (plant only)"
    )
    required_velocity_gain: Positive = Field(
        3.0, description="lambda of qdot_r = qdot_d + lambda (q_d - q) [1/s]"
    )

    @field_validator("axis")
    @classmethod
    def _unit_axis(cls, axis: Vec3) -> Vec3:
        norm = math.sqrt(sum(a * a for a in axis))
        if abs(norm - 1.0) > 1e-9:
            raise ValueError(f"axis must be a unit vector (its norm is {norm:.6g})")
        return axis


class Inertial(Model):
    """Rigid-body parameters in the link's body frame (the joint frame)."""

    mass: Annotated[Positive, PlausibleRange(0.1, 50_000.0, "kg", (GRAMS, TONNES))] = Field(description="mass [kg]")
    com: Annotated[Vec3, PlausibleRange(0.0, 50.0, "m", (MM, CM), measure="norm")] = Field(
        description="centre of mass in the body frame [m]"
    )
    inertia: tuple[Vec3, Vec3, Vec3] = Field(
        description="inertia tensor about the centre of mass, body axes [kg m^2]"
    )

    @field_validator("inertia")
    @classmethod
    def _physical_inertia(cls, inertia: tuple[Vec3, Vec3, Vec3]) -> tuple[Vec3, Vec3, Vec3]:
        i = np.array(inertia, dtype=float)
        if not np.allclose(i, i.T, rtol=0, atol=1e-9 * max(1.0, np.abs(i).max())):
            raise ValueError("inertia must be symmetric")
        eig = np.linalg.eigvalsh(i)
        if eig[0] <= 0:
            raise ValueError(
                f"inertia must be positive definite (smallest eigenvalue {eig[0]:.4g} kg m^2)"
            )
        if eig[0] + eig[1] < eig[2] * (1 - 1e-9):
            raise ValueError("inertia violates the triangle inequality of principal moments")
        return inertia


class Adaptation(Model):
    """Parameter adaptation with projection (Zhu Def. 2.11) for one parameter group."""

    enabled: Flag = Field(False, description="adapt this group on line")
    rate: Positive = Field(
        1.0e-2, description="normalised update gain: rho_i = rate * (half-width of element i's band)^2"
    )
    bound_fraction: Annotated[float, Strict(), Field(gt=0, lt=1)] = Field(
        0.5, description="projection bounds at nominal*(1 -/+ fraction), ordered per element"
    )


class LinkControl(Model):
    """Gains of a link's rigid-body controller and its inertial-parameter adaptation."""

    velocity_gain: Positive = Field(
        5.0, description="K_A = velocity_gain * I in F*_r = Y theta + K_A (V_r - V) [N s/m]"
    )
    adaptation: Adaptation = Adaptation()


class Friction(Model):
    """Smooth Coulomb + viscous piston friction, linear in its four parameters.

    ``f_fric = F_Cp s+(v) - F_Cn s-(v) + b_p v s+(v) + b_n v s-(v)``, with
    ``s+(v) = (1 + tanh(v / v_s)) / 2`` and ``s- = 1 - s+`` (VDC_NOTES sec. 7 alternative).
    """

    coulomb_positive: NonNegative = Field(4000.0, description="F_Cp [N]")
    coulomb_negative: NonNegative = Field(4000.0, description="F_Cn [N]")
    viscous_positive: NonNegative = Field(3000.0, description="b_p [N s/m]")
    viscous_negative: NonNegative = Field(3000.0, description="b_n [N s/m]")
    smoothing_velocity: Positive = Field(0.0005, description="v_s of the tanh switch [m/s]")


class Cylinder(Model):
    """Double-acting hydraulic cylinder."""

    bore: Annotated[Positive, PlausibleRange(0.005, 0.5, "m", (MM, CM))] = Field(description="piston diameter [m]")
    rod: Annotated[NonNegative, PlausibleRange(0.0, 0.5, "m", (MM, CM))] = Field(
        description="rod diameter [m]; 0 for a symmetric rack cylinder"
    )
    stroke: Annotated[Positive, PlausibleRange(0.005, 10.0, "m", (MM, CM))] = Field(description="maximum stroke l0 [m]")
    closed_length: Annotated[Positive, PlausibleRange(0.02, 15.0, "m", (MM, CM))] = Field(
        1.0, description="pin-to-pin length at x = 0 [m]"
    )
    dead_volume_a: NonNegative = Field(0.0, description="hose + chamber dead volume, side A [m^3]")
    dead_volume_b: NonNegative = Field(0.0, description="hose + chamber dead volume, side B [m^3]")
    bulk_modulus: Annotated[Positive, PlausibleRange(1.0e8, 2.5e9, "Pa", (BAR, MPA))] = Field(
        9.0e8, description="effective bulk modulus beta [Pa]"
    )
    leakage: NonNegative = Field(0.0, description="internal leakage c_l [m^5/(N s)] (plant)")
    friction: Friction = Friction()

    @model_validator(mode="after")
    def _rod_fits(self) -> Cylinder:
        if self.rod >= self.bore:
            raise ValueError(f"rod ({self.rod} m) must be thinner than the bore ({self.bore} m)")
        return self

    @property
    def area_a(self) -> float:
        return math.pi / 4 * self.bore**2

    @property
    def area_b(self) -> float:
        # A rack cylinder with rod 0 has pistons of equal area on both sides.
        return math.pi / 4 * (self.bore**2 - self.rod**2)


class Valve(Model):
    """Servo valve, critically centred, four orifices with c = Q_N / sqrt(dp_N)."""

    nominal_flow: Annotated[Positive, PlausibleRange(1.0e-6, 0.05, "m^3/s", (LITRES_PER_MINUTE,))] = Field(
        description="Q_N at full command per notch [m^3/s]"
    )
    nominal_pressure_drop: Annotated[Positive, PlausibleRange(1.0e5, 20.0e6, "Pa", (BAR, MPA))] = Field(
        3.5e6, description="dp_N per notch [Pa]"
    )
    natural_frequency: Positive = Field(30.0, description="spool dynamics (plant) [Hz]")
    damping: Positive = Field(0.707, description="spool damping ratio (plant)")

    @property
    def coefficient(self) -> float:
        return self.nominal_flow / math.sqrt(self.nominal_pressure_drop)


class HydraulicControl(Model):
    """Gains of the cylinder control law (P-II eq. 38) and its adaptation groups."""

    force_gain: Positive = Field(description="k_f on the piston force error [m^2/(N s)]")
    velocity_gain: Positive = Field(description="k_x on the piston velocity error [m]")
    friction_adaptation: Adaptation = Adaptation()
    cylinder_adaptation: Adaptation = Adaptation()
    valve_adaptation: Adaptation = Field(
        Adaptation(),
        description="the valve's orifice coefficients theta_v = [c_p1, c_n1, c_p2, c_n2] (P-II eqs. 42, 45, 48)",
    )


class Hydraulics(Model):
    """Nominal supply and tank pressures of the hydraulic circuit."""

    supply_pressure: Annotated[Positive, PlausibleRange(1.0e6, 60.0e6, "Pa", (BAR, MPA))] = Field(
        20.0e6, description="p_s nominal [Pa]"
    )
    tank_pressure: Annotated[NonNegative, PlausibleRange(0.0, 5.0e6, "Pa")] = Field(0.0, description="p_t nominal [Pa]")

    @model_validator(mode="after")
    def _ordered(self) -> Hydraulics:
        if self.tank_pressure >= self.supply_pressure:
            raise ValueError("tank_pressure must be below supply_pressure")
        return self


class ControlLoop(Model):
    """The control task: its rate and the filter of the required piston force derivative."""

    rate_hz: Annotated[Positive, PlausibleRange(50.0, 100_000.0, "Hz")] = Field(1000.0, description="control rate [Hz]")
    force_derivative_filter_hz: Positive = Field(
        8.0, description="cut-off of the filtered numerical derivative of f_pr [Hz]"
    )
