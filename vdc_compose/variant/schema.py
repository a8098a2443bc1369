"""The parts of the variant format: immutable pydantic models, SI units throughout.

Links, cylinders, valves, adaptation groups and the schema models of the shipped kinds; the
``Variant`` itself and its kind unions (built from the kind registry) are in ``format.py``.
Field descriptions carry the unit in brackets; they end up in the JSON Schema printed by
``vdc-compose schema``.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator, model_validator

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

    xyz: Vec3 = Field((0.0, 0.0, 0.0), description="translation in the parent frame [m]")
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

    mass: Positive = Field(description="mass [kg]")
    com: Vec3 = Field(description="centre of mass in the body frame [m]")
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


class Link(Model):
    """A rigid body hung on a joint from its parent (the base or another link)."""

    name: Name
    parent: Name = Field(description="name of the parent link, or of the base")
    joint: Joint
    inertial: Inertial
    control: LinkControl = LinkControl()


class Payload(Model):
    """A load carried by the tool object, rigidly: a point mass by default."""

    mass: NonNegative = Field(0.0, description="payload mass [kg]")
    com: Vec3 = Field((0.0, 0.0, 0.0), description="payload centre of mass in the tool frame [m]")


class Tool(Model):
    """The tool object at the end of a chain (P-I object 4): a rigid body fixed to its parent
    link, with an environment cut {G}. In free space ``^G F_r = ^G F = 0`` (P-I eqs. 19, 39)."""

    name: Name
    parent: Name = Field(description="the link the tool hangs from")
    origin: Origin = Field(Origin(), description="fixed placement of the tool frame in the parent frame")
    inertial: Inertial
    payload: Payload = Payload()
    environment: Literal["free_space"] = Field(
        "free_space", description="the environment cut {G}: free_space (no contact, ^G F = 0)"
    )
    control: LinkControl = LinkControl()

    def total_inertial(self) -> tuple[float, tuple[float, float, float], tuple]:
        """Mass, centre of mass and inertia about it of tool + payload (parallel axes)."""
        m1, m2 = self.inertial.mass, self.payload.mass
        c1, c2 = np.array(self.inertial.com), np.array(self.payload.com)
        mass = m1 + m2
        com = (m1 * c1 + m2 * c2) / mass
        inertia = np.array(self.inertial.inertia, dtype=float)
        for m, c in ((m1, c1), (m2, c2)):
            d = c - com
            inertia = inertia + m * (d @ d * np.eye(3) - np.outer(d, d))
        return mass, tuple(float(v) for v in com), tuple(tuple(float(v) for v in row) for row in inertia)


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

    bore: Positive = Field(description="piston diameter [m]")
    rod: NonNegative = Field(description="rod diameter [m]; 0 for a symmetric rack cylinder")
    stroke: Positive = Field(description="maximum stroke l0 [m]")
    closed_length: Positive = Field(1.0, description="pin-to-pin length at x = 0 [m]")
    dead_volume_a: NonNegative = Field(0.0, description="hose + chamber dead volume, side A [m^3]")
    dead_volume_b: NonNegative = Field(0.0, description="hose + chamber dead volume, side B [m^3]")
    bulk_modulus: Positive = Field(9.0e8, description="effective bulk modulus beta [Pa]")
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

    nominal_flow: Positive = Field(description="Q_N at full command per notch [m^3/s]")
    nominal_pressure_drop: Positive = Field(3.5e6, description="dp_N per notch [Pa]")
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


class TriangleMount(Model):
    """Cylinder between two pins at distances a and b from the joint axis.

    ``L(q) = sqrt(a^2 + b^2 - 2 a b cos(q + phi0))`` (VDC_NOTES section 6).
    """

    a: Positive = Field(description="joint axis to the cylinder's base pin [m]")
    b: Positive = Field(description="joint axis to the cylinder's rod pin [m]")
    phi0: Real = Field(description="angle between the two pin arms at q = 0 [rad]")


class _ActuatorBase(Model):
    name: Name
    joint: Name = Field(description="the joint this actuator drives")
    cylinder: Cylinder
    valve: Valve
    control: HydraulicControl


class TriangleCylinderActuator(_ActuatorBase):
    """Revolute joint driven by a cylinder through a triangle mechanism (lift, tilt)."""

    kind: Literal["triangle_cylinder"]
    mount: TriangleMount


class BacklashInverse(Model):
    """Adaptive smooth backlash inverse of a geared actuator (P-II section 5).

    ``v_bc = Y_bc(udot_tr) theta_bc``, ``theta_bc = [1/m, c_r, c_l]`` (P-II eq. 55), and the
    required joint velocity of P-II eq. 62 with the smooth switches of eqs. 52 and 54.
    """

    inverse_slope: Positive = Field(1.0, description="1/m, initial estimate [1]")
    right_offset: Real = Field(0.0, description="c_r, initial estimate [rad]")
    left_offset: Real = Field(0.0, description="c_l, initial estimate [rad]")
    lower: tuple[Real, Real, Real] = Field((0.9, 0.0, -0.01), description="bounds of [1/m, c_r, c_l]")
    upper: tuple[Real, Real, Real] = Field((1.1, 0.01, 0.0), description="bounds of [1/m, c_r, c_l]")
    switch_width: Positive = Field(0.005, description="c of eta_c(x) = (tanh((x - x_o)/c) + 1)/2 [rad/s]")
    switch_offset: NonNegative = Field(0.0005, description="x_o of eta_c [rad/s]")
    selective_gain: Positive = Field(1000.0, description="c_s of eta_s(x) = 1 - tanh(c_s |x|) [1/rad]")
    jump_gain: Positive = Field(0.05, description="c_k, boundary gain of the jump between c_l and c_r [rad/s]")
    adaptation: Adaptation = Adaptation(enabled=True)

    @model_validator(mode="after")
    def _bounds(self) -> BacklashInverse:
        for i, name in enumerate(("1/m", "c_r", "c_l")):
            if not self.lower[i] < self.upper[i]:
                raise ValueError(f"backlash bounds inverted for {name}: lower {self.lower[i]} >= upper {self.upper[i]}")
        initial = (self.inverse_slope, self.right_offset, self.left_offset)
        for i, name in enumerate(("1/m", "c_r", "c_l")):
            if not self.lower[i] <= initial[i] <= self.upper[i]:
                raise ValueError(f"initial {name} = {initial[i]} lies outside its bounds "
                                 f"[{self.lower[i]}, {self.upper[i]}]")  # fmt: skip
        return self


class RackAndPinionActuator(_ActuatorBase):
    """Revolute joint driven by a rack-and-pinion with a hydraulic rack (P-II)."""

    kind: Literal["rack_and_pinion"]
    gear_ratio: Positive = Field(description="u_p: rack travel per pinion angle [m/rad]")
    rack_mass: NonNegative = Field(0.0, description="moving rack + piston mass [kg]")
    backlash: BacklashInverse | None = Field(None, description="adaptive backlash inverse (P-II)")


class HelicalRotaryActuator(_ActuatorBase):
    """Revolute joint driven by a helical-gear hydraulic rotary actuator (P-IV): a symmetric
    piston whose axial travel a helical spline turns into shaft rotation.

    ``xdot_c = u qdot`` (P-IV eqs. 12-14, 34-36) and ``f_cr = tau_r / u`` (eqs. 27-29,
    55-57), i.e. output torque = piston force x u with ``u = lead / (2 pi)``; zero angle
    at mid-stroke. Gear friction is carried by the piston friction model (adapted).
    """

    kind: Literal["helical_rotary"]
    gear_ratio: Positive = Field(description="u_i = helix lead / (2 pi): piston travel per output angle [m/rad]")
    backlash: BacklashInverse | None = Field(None, description="adaptive backlash inverse (P-IV sec. 4.5)")


class LinearCylinderActuator(_ActuatorBase):
    """Prismatic joint driven directly by a cylinder (x = joint coordinate + offset)."""

    kind: Literal["linear_cylinder"]
    offset: Real = Field(0.0, description="piston position x at joint coordinate 0 [m]")


class SeriesSpring(Model):
    """Spring of a hydraulic series elastic actuator with a pretension zone (P-VI eqs. 33-34):
    slope ``k_inner`` for ``|x_sp| <= pretension``, ``k_outer`` beyond, continuous force,
    smooth switches ``eta(x) = (tanh((x - x_o)/c) + 1)/2``."""

    k_inner: Positive = Field(1.0e6, description="stiffness inside the pretension zone (1000 N/mm, P-VI) [N/m]")
    k_outer: Positive = Field(5.0e5, description="stiffness beyond the pretension zone (500 N/mm, P-VI) [N/m]")
    pretension: Positive = Field(
        0.005, description="half-width x_pr of the pretension zone [m] (not printed in P-V/P-VI; our choice)"
    )
    switch_width: Positive = Field(2.0e-4, description="c_eta of the smooth switch (P-VI eq. 34) [m]")
    switch_offset: NonNegative = Field(0.0, description="x_o of the smooth switch (P-VI eq. 34) [m]")
    range: Positive = Field(0.015, description="measuring range of the compression sensor (MTS, P-VI) [m]")

    @model_validator(mode="after")
    def _zone(self) -> SeriesSpring:
        if not self.pretension < self.range:
            raise ValueError(f"pretension zone inverted: pretension ({self.pretension} m) must lie inside the "
                             f"compression range ({self.range} m)")  # fmt: skip
        if not self.switch_width < self.pretension:
            raise ValueError(f"switch_width ({self.switch_width} m) must be narrower than the pretension zone "
                             f"({self.pretension} m)")  # fmt: skip
        return self


class Impedance(Model):
    """Target impedance in required-velocity form (P-VI eq. 37):
    ``xdot_r = xdot_dl + D_x (x_dl - x_l) + D_d (f_d - f_e)``, ``D_d = 1/K_d``, ``D_x = K_x/K_d``
    (eqs. 38-39). P-VI prints D_x = 5e-5 and D_d = 1.75; by units (D_x [1/s] multiplies a
    position error, D_d [m/(N s)] a force error) and by eqs. 38-39 they are swapped: a 1 kN
    force error times 1.75 m/(N s) would ask for 1750 m/s. Defaults: D_x = 1.75, D_d = 5e-5."""

    stiffness_gain: Positive = Field(1.75, description="D_x = K_x / K_d [1/s]")
    force_gain: NonNegative = Field(5.0e-5, description="D_d = 1 / K_d [m/(N s)]; 0 = no impedance")
    desired_force: Real = Field(0.0, description="f_d, force the load should exert on the environment [N]")


class SeriesElasticControl(HydraulicControl):
    """Inner VDC loop of the HSEA: the cylinder law (P-II eq. 38) plus the spring and piston."""

    spring_gain: Positive = Field(
        30.0, description="lambda_s of xdot_cr = xdot_lr + (fdot_sr + lambda_s (f_sr - f_s)) / k(x_sp) [1/s]"
    )
    piston_velocity_gain: Positive = Field(200.0, description="K_p of the piston body's required force [N s/m]")


class LinearHseaControl(Model):
    """P-V linear full-state feedback (eq. 13) with the position-based impedance controller
    (eqs. 17-23): ``u = K1 (x_ref - x_l) + K2 (x_ref - x_c) - K3 xdot_l - K4 xdot_c - K5 p_l``,
    ``x_ref = x_r - x_e``, ``M_d xddot_e + B_d xdot_e + K_d x_e = f_e - f_r``."""

    position_gain_load: NonNegative = Field(4.0, description="K1 on the load position error [1/m]")
    position_gain_cylinder: NonNegative = Field(
        3.0, description="K2 on the cylinder position error [1/m] (6 oscillates near the retracted end)"
    )
    velocity_gain_load: NonNegative = Field(0.0, description="K3 on the load velocity [s/m]")
    velocity_gain_cylinder: NonNegative = Field(0.05, description="K4 on the cylinder velocity [s/m]")
    pressure_gain: NonNegative = Field(1.0e-8, description="K5 on the load pressure p_l [1/Pa]")
    contact_stiffness: Positive = Field(5.0e5, description="K_d of eq. 20 (the spring stiffness, P-V) [N/m]")
    contact_frequency_hz: Positive = Field(7.95, description="omega_n / 2 pi of eq. 21 (P-V: 7.95 Hz) [Hz]")
    contact_damping: Positive = Field(1.0, description="zeta of eq. 22 [1]")
    desired_force: Real = Field(0.0, description="f_r of eq. 19 (P-V: 0) [N]")
    impedance: Flag = Field(True, description="position-based impedance outer loop on (x_e = 0 when off)")


class SeriesElasticActuator(_ActuatorBase):
    """Hydraulic series elastic actuator (P-V, P-VI): cylinder -> piston (mass) -> spring with
    a pretension zone -> load on a prismatic joint; piston position ``x_c = offset + q + x_sp``.
    Sensors: the load joint ``q``, ``dq``, spring compression ``x_sp.<name>``, ``dx_sp.<name>``."""

    kind: Literal["series_elastic_cylinder"]
    offset: Real = Field(0.0, description="piston position x_c at load coordinate 0 and no compression [m]")
    piston_mass: Positive = Field(2.0, description="moving piston + rod mass (P-V Table 1: 2 kg) [kg]")
    spring: SeriesSpring = SeriesSpring()
    control: SeriesElasticControl
    impedance: Impedance = Impedance()
    environment: Literal["free_space", "passive_contact"] = Field(
        "passive_contact", description="the load's environment cut: free_space (^G F = 0) or passive_contact "
        "(a boundary taken as an assumption in the certificate)"
    )
    linear: LinearHseaControl = LinearHseaControl()




class FixedBase(Model):
    kind: Literal["fixed"] = "fixed"
    name: Name = "base"
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="gravitational acceleration, base frame [m/s^2]")


BASE_SIGNAL_GROUPS = ("velocity", "acceleration", "pose")


class FloatingBase(Model):
    """A 6-DOF moving platform whose motion comes in as sensor estimates (IMU), thesis
    section 3.2.1 / P-III: ``v_base.*``, ``dv_base.*`` in the base frame and ``pose_base.*``
    (position and roll-pitch-yaw in the inertial frame). The base cut has ``V_r = V``."""

    kind: Literal["floating"]
    name: Name = "base"
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="gravitational acceleration, inertial frame [m/s^2]")
    signals: tuple[Literal["velocity", "acceleration", "pose"], ...] = Field(
        description="estimate groups the platform provides: velocity, acceleration and pose (all needed)"
    )

    @field_validator("signals")
    @classmethod
    def _all_groups(cls, signals):
        missing = [g for g in BASE_SIGNAL_GROUPS if g not in signals]
        if missing:
            raise ValueError(f"a floating base needs its {', '.join(missing)} estimate signals "
                             f"(v_base.*, dv_base.*, pose_base.*); add them to 'signals'")  # fmt: skip
        return signals




class Hydraulics(Model):
    """Nominal supply and tank pressures of the hydraulic circuit."""

    supply_pressure: Positive = Field(20.0e6, description="p_s nominal [Pa]")
    tank_pressure: NonNegative = Field(0.0, description="p_t nominal [Pa]")

    @model_validator(mode="after")
    def _ordered(self) -> Hydraulics:
        if self.tank_pressure >= self.supply_pressure:
            raise ValueError("tank_pressure must be below supply_pressure")
        return self


class ControlLoop(Model):
    """The control task: its rate and the filter of the required piston force derivative."""

    rate_hz: Positive = Field(1000.0, description="control rate [Hz]")
    force_derivative_filter_hz: Positive = Field(
        8.0, description="cut-off of the filtered numerical derivative of f_pr [Hz]"
    )


class JointSpaceReference(Model):
    """Every joint follows its own reference ``q_d.<joint>`` (VDC_NOTES section 3)."""

    kind: Literal["joint_space"] = "joint_space"


class CartesianTcpReference(Model):
    """The tool-centre point follows ``x_d.tcp.*``; the joints on its path get
    ``qdot_r = J_W^+ (xdot_d + Lambda (x_d - x))``, ``J_W^+ = W^-1 J^T (J W^-1 J^T)^-1``
    (P-I eqs. 27-29). Joints off the path keep joint-space references."""

    kind: Literal["cartesian_tcp"]
    tcp_link: Name = Field(
        description="link (or the tool object) that carries the tool-centre point; passive joints on "
        "its path get the anti-sway required velocity qdot_r = lambda (0 - q) of P-I eq. 30"
    )
    tcp_offset: Vec3 = Field((0.0, 0.0, 0.0), description="TCP in the frame of tcp_link [m]")
    gain: Positive = Field(6.0, description="Lambda of the Cartesian position feedback [1/s]")
    weights: dict[Name, Positive] = Field(
        default_factory=dict, description="joint name -> weight in W (default 1); heavier moves less"
    )
    singularity_floor: Positive = Field(
        1.0e-8, description="smallest det(J W^-1 J^T) used in the inverse [m^6]"
    )
    sway_gain: Positive = Field(
        13.0, description="anti-sway lambda of P-I eq. 30 (lambda_61 = lambda_63 = 13) for passive joints "
        "on the TCP path, on the tool's horizontal offset from the vertical through the first one [1/s]"
    )


class CartesianPoseReference(Model):
    """6-DOF tool pose: position ``x_d.tcp.*`` and orientation ``rpy_d.tcp.*`` with the desired
    angular velocity ``w_d.tcp.*`` (base frame). ``xdot_r = xdot_d + Lambda (x_d - x)``,
    ``w_r = w_d + Lambda_o e_o`` with ``e_o = vee(R_d R^T - R R_d^T) / 2`` (sin of the error
    angle times its axis), and ``qdot_r = J^-1 [xdot_r; w_r]`` over exactly six actuated
    joints (arm 3 + wrist 3: square). An extension of P-I eqs. 27-29 to orientation; P-IV
    itself commands the wrist in joint space."""

    kind: Literal["cartesian_pose"]
    tcp_link: Name = Field(description="link (or the tool object) that carries the TCP frame")
    tcp_offset: Vec3 = Field((0.0, 0.0, 0.0), description="TCP in the frame of tcp_link [m]")
    gain: Positive = Field(6.0, description="Lambda of the position feedback [1/s]")
    orientation_gain: Positive = Field(6.0, description="Lambda_o of the orientation feedback [1/s]")
    singularity_floor: Positive = Field(
        1.0e-4, description="|det J| below which the inverse is damped and the status bit set [m^3]"
    )


