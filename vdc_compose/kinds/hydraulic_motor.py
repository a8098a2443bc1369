"""Valve-controlled hydraulic motor driving a revolute joint through a gear stage (slew drive).

The common slew drive of forestry and loader cranes: a motor of displacement ``D`` [m^3/rad]
turns a pinion on the slewing ring; ``gear_ratio`` ``r`` is the motor angle per joint angle
(ring teeth / pinion teeth, times a gearbox). Motor model (Merritt, Hydraulic Control Systems,
sec. 5.2; constant chamber volumes ``V_a``, ``V_b`` of motor half and hose):

    tau_m = eta_m D (p_a - p_b) - friction,        tau_joint = r tau_m
    V_a / beta  pdot_a = Q_a - (D / eta_v) theta_m_dot - c_l (p_a - p_b)
    V_b / beta  pdot_b = -Q_b + (D / eta_v) theta_m_dot + c_l (p_a - p_b)

with the mechanical efficiency ``eta_m`` on the torque, the volumetric efficiency ``eta_v`` on
the flow per radian and the cross-port leakage ``c_l``. Divided by ``x_a = V_a / (eta_m D)`` this
is the cylinder's ``fdot_p = beta [u_f - (A_a/x_a + A_b/x_b) xdot - c_l (p_a - p_b)(1/x_a + 1/x_b)]``
with ``f_p = tau_m``, ``x = theta_m``, force area ``eta_m D`` and flow area ``D / eta_v``: the
motor *is* a cylinder of constant chamber lengths, so its control law, valve inverse and
lemma are the cylinder's (P-II eqs. 37-38, 74-75), and the gear stage is a transmission
``xdot = r qdot``, ``f_cr = tau_r / r``, power preserving like the others. The piston position
of that cylinder is fixed mid-way along a virtual stroke (no end stops, constant volumes).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds import adaptation, cylinder_actuator
from vdc_compose.kinds.cylinder_actuator import Transmission
from vdc_compose.kinds.hydraulic_cylinder import PistonMotion
from vdc_compose.kinds.model import NONNEGATIVE, POSITIVE, Param, SubsystemModel
from vdc_compose.kinds.protocol import BuildContext, EntryError, Kind, PlantPart
from vdc_compose.variant.schema import Cylinder, Friction, HydraulicControl, Model, Name, Positive, Valve

VIRTUAL_STROKE = 2.0  # rad of motor angle; the equivalent piston sits at its middle, always


class HydraulicMotor(Model):
    """A hydraulic motor with its port volumes (catalogue figures at rated conditions)."""

    displacement: Positive = Field(description="D: displaced volume per motor radian [m^3/rad] (cc/rev / 2 pi)")
    volumetric_efficiency: float = Field(
        0.95, gt=0, le=1, strict=True, description="eta_v: flow per radian is D / eta_v [1]"
    )
    mechanical_efficiency: float = Field(
        0.90, gt=0, le=1, strict=True, description="eta_m: shaft torque is eta_m D (p_a - p_b) [1]"
    )
    leakage: float = Field(0.0, ge=0, strict=True, description="cross-port leakage c_l [m^3/(s Pa)]")
    chamber_volume_a: Positive = Field(description="oil volume on side A: motor half and hose [m^3]")
    chamber_volume_b: Positive = Field(description="oil volume on side B: motor half and hose [m^3]")
    bulk_modulus: Positive = Field(9.0e8, description="effective bulk modulus beta [Pa]")
    friction: Friction = Field(Friction(), description="shaft friction: [N m] and [N m s/rad] at the motor")


class HydraulicMotorActuator(Model):
    """Revolute joint driven by a valve-controlled hydraulic motor through a gear stage (slew)."""

    kind: Literal["hydraulic_motor"]
    name: Name
    joint: Name = Field(description="the joint this actuator drives")
    motor: HydraulicMotor
    gear_ratio: Positive = Field(description="r: motor angle per joint angle (ring / pinion teeth x gearbox) [1]")
    valve: Valve
    control: HydraulicControl


def torque_area(motor: HydraulicMotor) -> float:
    return motor.mechanical_efficiency * motor.displacement


def flow_area(motor: HydraulicMotor) -> float:
    return motor.displacement / motor.volumetric_efficiency


@dataclasses.dataclass(frozen=True)
class _EquivalentCylinder:
    """The motor seen as the cylinder of the module docstring (what cylinder_actuator reads)."""

    name: str
    joint: str
    kind: str
    cylinder: Cylinder
    valve: Valve
    control: HydraulicControl
    source: HydraulicMotorActuator


def equivalent(actuator: HydraulicMotorActuator) -> _EquivalentCylinder:
    m, area = actuator.motor, torque_area(actuator.motor)
    cylinder = Cylinder(bore=math.sqrt(4 * area / math.pi), rod=0.0, stroke=VIRTUAL_STROKE,
                        dead_volume_a=m.chamber_volume_a - area * VIRTUAL_STROKE / 2,
                        dead_volume_b=m.chamber_volume_b - area * VIRTUAL_STROKE / 2,
                        bulk_modulus=m.bulk_modulus, leakage=m.leakage, friction=m.friction)  # fmt: skip
    return _EquivalentCylinder(actuator.name, actuator.joint, actuator.kind, cylinder, actuator.valve,
                               actuator.control, actuator)  # fmt: skip


def params(equivalent_cylinder: _EquivalentCylinder) -> list[Param]:
    actuator = equivalent_cylinder.source
    return [
        Param("gear_ratio", (actuator.gear_ratio,), "1", "r: motor angle per joint angle", requires=POSITIVE),
        Param("leakage", (actuator.motor.leakage,), "m^3/(s Pa)", "cross-port leakage c_l compensated in u_fd",
              requires=NONNEGATIVE),
    ]


def motion(sym: dict[str, ca.SX]) -> PistonMotion:
    r = sym["gear_ratio"]
    return PistonMotion(
        x=sym["stroke"] / 2,  # constant chamber volumes
        dx=r * sym["dq"], dx_r=r * sym["dq_r"],
        f_cr=sym["tau_r"] / r,  # tau_joint = r tau_m
        singular=ca.SX(0), leakage=sym["leakage"],
    )  # fmt: skip


def build(actuator: HydraulicMotorActuator, ctx: BuildContext) -> SubsystemModel:
    """The cylinder's kernels on the equivalent cylinder; its flow-area group nominal D / eta_v."""
    link = ctx.sog.link_of_joint(actuator.joint)
    model = cylinder_actuator.build(equivalent(actuator), link, ctx.prefix, ctx.dt, ctx.filter_hz,
                                    Transmission(params, motion))  # fmt: skip
    m = actuator.motor
    flow = adaptation.adaptation_params(
        "cylinder", (1.0 / m.bulk_modulus, flow_area(m), flow_area(m)), actuator.control.cylinder_adaptation,
        ctx.dt, "1/Pa, m^3/rad", "motor parameters [1/beta, D/eta_v, D/eta_v] (flow per radian)")  # fmt: skip
    replaced = {p.name: p for p in flow}
    return model.replace(params=tuple(replaced.get(p.name, p) for p in model.params))


def ledger(ctx, node):
    """The cylinder's ledger on the equivalent cylinder: port closed by the cylinder lemma."""
    return cylinder_actuator.ledger(ctx, dataclasses.replace(node, model=equivalent(node.model)))


def check(variant, k: int, actuator: HydraulicMotorActuator, link) -> None:
    """A revolute joint; chamber volumes larger than half the virtual stroke's displacement."""
    cylinder_actuator.check_joint_type(variant, k, actuator, link, "revolute")
    _check_valve_capacity(variant, k, actuator, link)
    m = actuator.motor
    least = max(torque_area(m), flow_area(m)) * VIRTUAL_STROKE / 2
    for side in ("a", "b"):
        if getattr(m, f"chamber_volume_{side}") <= least:
            raise EntryError(("actuators", k, "motor", f"chamber_volume_{side}"),
                             f"must exceed D / eta_v = {least:.4g} m^3 (one radian of motor displacement: "
                             "the port volume of the motor half and its hose)")  # fmt: skip


def _check_valve_capacity(variant, k: int, actuator: HydraulicMotorActuator, link) -> None:
    """The valve at full opening must turn the joint at a useful fraction of its velocity limit
    (as cylinder_actuator.check_valve_capacity: a unit slip in displacement, flow or pressure)."""
    window = variant.hydraulics.supply_pressure - variant.hydraulics.tank_pressure
    speed = actuator.valve.coefficient * math.sqrt(window / 2) / flow_area(actuator.motor) / actuator.gear_ratio
    limit = link.joint.limits.velocity
    if speed < cylinder_actuator.MIN_VALVE_SPEED_FRACTION * limit:
        raise EntryError(("actuators", k, "motor", "displacement"),
                         f"at full opening the valve turns joint '{link.joint.name}' at most {speed:.3g} rad/s, under "
                         f"{cylinder_actuator.MIN_VALVE_SPEED_FRACTION:.0%} of its velocity limit {limit:g} rad/s "
                         "(displacement in m^3/rad? 100 cc/rev is 1.59e-5)")  # fmt: skip


def plant(actuator: HydraulicMotorActuator, lib) -> PlantPart:
    """The plant's motor: force area eta_m D, flow area D / eta_v, constant volumes, no end stop."""
    m, r = actuator.motor, actuator.gear_ratio
    half = VIRTUAL_STROKE / 2
    f = m.friction
    return PlantPart(
        position=lambda q: (lib.constant(half), lib.constant(r)),
        area_a=torque_area(m), area_b=torque_area(m), flow_area_a=flow_area(m), flow_area_b=flow_area(m),
        stroke=VIRTUAL_STROKE, dead_volume_a=m.chamber_volume_a - flow_area(m) * half,
        dead_volume_b=m.chamber_volume_b - flow_area(m) * half, bulk_modulus=m.bulk_modulus, leakage=m.leakage,
        coulomb=0.5 * (f.coulomb_positive + f.coulomb_negative),
        viscous=0.5 * (f.viscous_positive + f.viscous_negative),
    )  # fmt: skip


ASSUMPTION = (
    "Hydraulic motor (hydraulic_motor.py): the cylinder lemma applies to the motor as the cylinder of force "
    "area eta_m D, flow area D / eta_v and constant chamber lengths V / (eta_m D); the efficiencies are "
    "constants and the gear stage is ideal (no backlash, its friction lumped into the motor's)"
)

KIND = Kind(
    "hydraulic_motor", "actuator", "valve-controlled hydraulic motor (displacement, volumetric and mechanical "
    "efficiency, leakage) driving a revolute joint through a gear stage (pinion on a slewing ring)",
    build, ledger, schema=HydraulicMotorActuator, tag="hydraulic_motor", label="actuator", check=check,
    plant=plant, assumptions=(*cylinder_actuator.ASSUMPTIONS, ASSUMPTION),
    shared_sensors=cylinder_actuator.SHARED_SIGNALS,
)  # fmt: skip
