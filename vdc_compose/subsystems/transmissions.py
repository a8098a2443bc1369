"""Transmissions from a joint to a piston: triangle, rack and pinion, direct, helical gear.

Each maps the joint position, velocity, required velocity and required torque to the
piston position, velocities and required force so that the actuator port is power
preserving: ``(qdot_r - qdot)(tau_r - tau) == (xdot_r - xdot)(f_cr - f_c)``
(VDC_NOTES section 6).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from vdc_compose.subsystems.hydraulic_cylinder import PistonMotion
from vdc_compose.subsystems.protocol import NONNEGATIVE, POSITIVE, SIGN, Param
from vdc_compose.variant.schema import (
    HelicalRotaryActuator,
    LinearCylinderActuator,
    RackAndPinionActuator,
    TriangleCylinderActuator,
)


@dataclass(frozen=True)
class Transmission:
    params: Callable[[object], list[Param]]
    motion: Callable[[dict[str, ca.SX]], PistonMotion]


def _triangle_params(act: TriangleCylinderActuator) -> list[Param]:
    m = act.mount
    sign = 1.0 if math.sin(m.phi0) >= 0 else -1.0  # sign of dL/dq over the range
    return [
        Param("mount_a", (m.a,), "m", "joint axis to the cylinder's base pin", requires=POSITIVE),
        Param("mount_b", (m.b,), "m", "joint axis to the cylinder's rod pin", requires=POSITIVE),
        Param("mount_phi0", (m.phi0,), "rad", "angle offset: L(q) uses cos(q + phi0)"),
        Param("closed_length", (act.cylinder.closed_length,), "m", "pin-to-pin length at x = 0", requires=POSITIVE),
        Param("jacobian_sign", (sign,), "1", "sign of dL/dq over the joint range", requires=SIGN),
        Param("jacobian_min", (1.0e-3,), "m/rad", "smallest |dL/dq| used to map torque to force", requires=POSITIVE),
    ]


def _triangle_motion(sym: dict[str, ca.SX]) -> PistonMotion:
    a, b, angle = sym["mount_a"], sym["mount_b"], sym["q"] + sym["mount_phi0"]
    length = ca.sqrt(ca.fmax(a**2 + b**2 - 2 * a * b * ca.cos(angle), 1e-12))
    jacobian = a * b * ca.sin(angle) / length  # dL/dq
    sign = sym["jacobian_sign"]
    floored = sign * ca.fmax(sign * jacobian, sym["jacobian_min"])
    return PistonMotion(
        x=length - sym["closed_length"],
        dx=jacobian * sym["dq"],
        dx_r=jacobian * sym["dq_r"],
        f_cr=sym["tau_r"] / floored,  # tau = (dL/dq) f_c in the massless-cylinder limit
        singular=sign * jacobian < sym["jacobian_min"],
    )


def _rack_params(act: RackAndPinionActuator) -> list[Param]:
    return [
        Param("gear_ratio", (act.gear_ratio,), "m/rad", "u_p: rack travel per pinion angle", requires=POSITIVE),
        Param("rack_mass", (act.rack_mass,), "kg", "moving rack and piston mass", requires=NONNEGATIVE),
        Param("rack_velocity_gain", (5.0,), "N s/m", "K of the rack body's required force", requires=POSITIVE),
    ]


def _rack_motion(sym: dict[str, ca.SX]) -> PistonMotion:
    up = sym["gear_ratio"]
    dx, dx_r = up * sym["dq"], up * sym["dq_r"]
    # P-II eq. 36: f_cr = tau_r / u_p + z^T F*_r of the rack, with F*_r = m xddot_r + K (xdot_r - xdot).
    rack_force = sym["rack_mass"] * up * sym["ddq_r"] + sym["rack_velocity_gain"] * (dx_r - dx)
    return PistonMotion(
        x=sym["stroke"] / 2 + up * sym["q"],  # zero angle at mid-stroke
        dx=dx,
        dx_r=dx_r,
        f_cr=sym["tau_r"] / up + rack_force,
        singular=ca.SX(0),
    )


def _linear_params(act: LinearCylinderActuator) -> list[Param]:
    return [Param("offset", (act.offset,), "m", "piston position at joint coordinate 0")]


def _linear_motion(sym: dict[str, ca.SX]) -> PistonMotion:
    return PistonMotion(
        x=sym["offset"] + sym["q"], dx=sym["dq"], dx_r=sym["dq_r"], f_cr=sym["tau_r"],
        singular=ca.SX(0),
    )  # fmt: skip


def _helical_params(act: HelicalRotaryActuator) -> list[Param]:
    return [Param("gear_ratio", (act.gear_ratio,), "m/rad", "u_i = helix lead / (2 pi): piston travel per angle",
                  requires=POSITIVE)]


def _helical_motion(sym: dict[str, ca.SX]) -> PistonMotion:
    """Helical gear (P-IV): ``xdot_c = u qdot`` (eqs. 12-14, 34-36), ``f_cr = tau_r / u``
    (eqs. 55-57; no piston-mass term there), zero angle at mid-stroke."""
    u = sym["gear_ratio"]
    return PistonMotion(
        x=sym["stroke"] / 2 + u * sym["q"], dx=u * sym["dq"], dx_r=u * sym["dq_r"], f_cr=sym["tau_r"] / u,
        singular=ca.SX(0),
    )  # fmt: skip


TRANSMISSIONS: dict[str, Transmission] = {
    "triangle_cylinder": Transmission(_triangle_params, _triangle_motion),
    "rack_and_pinion": Transmission(_rack_params, _rack_motion),
    "linear_cylinder": Transmission(_linear_params, _linear_motion),
    "helical_rotary": Transmission(_helical_params, _helical_motion),
}
