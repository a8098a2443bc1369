"""Cylinder through a triangle mechanism driving a revolute joint (lift, tilt; VDC_NOTES section 6).

``L(q) = sqrt(a^2 + b^2 - 2 a b cos(q + phi0))``, ``x = L - closed_length``, ``dL/dq = a b sin(q + phi0) / L``:
written once (``pin_distance``) for the controller, the SOG check and both plants.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds import cylinder_actuator
from vdc_compose.kinds.cylinder_actuator import CylinderActuatorBase, Transmission
from vdc_compose.kinds.hydraulic_cylinder import PistonMotion
from vdc_compose.kinds.model import POSITIVE, SIGN, Param
from vdc_compose.kinds.protocol import PYTHON_MATH, EntryError
from vdc_compose.variant.plausible import CM, MM, PlausibleRange
from vdc_compose.variant.schema import Model, Positive, Real


class TriangleMount(Model):
    """Cylinder between two pins at distances a and b from the joint axis.

    ``L(q) = sqrt(a^2 + b^2 - 2 a b cos(q + phi0))`` (VDC_NOTES section 6).
    """

    a: Annotated[Positive, PlausibleRange(0.01, 10.0, "m", (MM, CM))] = Field(
        description="joint axis to the cylinder's base pin [m]"
    )
    b: Annotated[Positive, PlausibleRange(0.01, 10.0, "m", (MM, CM))] = Field(
        description="joint axis to the cylinder's rod pin [m]"
    )
    phi0: Real = Field(description="angle between the two pin arms at q = 0 [rad]")


class TriangleCylinderActuator(CylinderActuatorBase):
    """Revolute joint driven by a cylinder through a triangle mechanism (lift, tilt)."""

    kind: Literal["triangle_cylinder"]
    mount: TriangleMount


def pin_distance(a, b, angle, lib, floor=None):
    """``(L, dL/dq)`` of the triangle at ``angle = q + phi0``; ``floor`` keeps the root's argument
    positive (the controller's guard), ``lib`` is ``casadi`` or a ``PlantMath``."""
    square = a**2 + b**2 - 2 * a * b * lib.cos(angle)
    length = lib.sqrt(square if floor is None else lib.fmax(square, floor))
    return length, a * b * lib.sin(angle) / length


def params(act: TriangleCylinderActuator) -> list[Param]:
    m = act.mount
    sign = 1.0 if math.sin(m.phi0) >= 0 else -1.0  # sign of dL/dq over the range
    return [
        Param("mount_a", (m.a,), "m", "joint axis to the cylinder's base pin", requires=POSITIVE),
        Param("mount_b", (m.b,), "m", "joint axis to the cylinder's rod pin", requires=POSITIVE),
        Param("mount_phi0", (m.phi0,), "rad", "angle offset: L(q) uses cos(q + phi0)"),
        Param("closed_length", (act.cylinder.closed_length,), "m", "pin-to-pin length at x = 0", requires=POSITIVE),
        Param("jacobian_sign", (sign,), "1", "sign of dL/dq over the joint range", requires=SIGN),
        Param("jacobian_min", (1.0e-3,), "m/rad", "smallest |dL/dq| used to map torque to force",
              requires=POSITIVE),
    ]


def motion(sym: dict[str, ca.SX]) -> PistonMotion:
    a, b, angle = sym["mount_a"], sym["mount_b"], sym["q"] + sym["mount_phi0"]
    length, jacobian = pin_distance(a, b, angle, ca, floor=1e-12)  # jacobian = dL/dq
    sign = sym["jacobian_sign"]
    floored = sign * ca.fmax(sign * jacobian, sym["jacobian_min"])
    return PistonMotion(
        x=length - sym["closed_length"],
        dx=jacobian * sym["dq"],
        dx_r=jacobian * sym["dq_r"],
        f_cr=sym["tau_r"] / floored,  # tau = (dL/dq) f_c in the massless-cylinder limit
        singular=sign * jacobian < sym["jacobian_min"],
    )


def check(variant, k: int, actuator: TriangleCylinderActuator, link) -> None:
    """The triangle must close over the joint range and pass no dead point (dL/dq = 0)."""
    limits, stroke = link.joint.limits, actuator.cylinder.stroke
    m = actuator.mount
    lo_len, hi_len = abs(m.a - m.b), m.a + m.b
    closed = actuator.cylinder.closed_length
    for bound in (limits.lower, limits.upper):
        length, _ = pin_distance(m.a, m.b, bound + m.phi0, PYTHON_MATH, floor=0.0)
        x = length - closed
        if not 0.0 <= x <= stroke:
            raise EntryError(
                ("actuators", k, "mount"),
                f"triangle cannot close over the joint range: at {link.joint.name} = "
                f"{bound:g} rad the pin distance is {length:.4g} m, but the cylinder spans "
                f"[{closed:.4g}, {closed + stroke:.4g}] m (triangle sides a = {m.a}, "
                f"b = {m.b} allow [{lo_len:.4g}, {hi_len:.4g}] m)",
            )  # fmt: skip
    s_lo = math.sin(limits.lower + m.phi0)
    s_hi = math.sin(limits.upper + m.phi0)
    span = limits.upper - limits.lower
    crosses = s_lo * s_hi <= 0 or span + 1e-12 >= math.pi
    if crosses:
        raise EntryError(
            ("actuators", k, "mount"),
            "the triangle passes a dead point (dL/dq = 0) inside the joint range; "
            "choose phi0 so that q + phi0 stays within (0, pi) or (-pi, 0)",
        )  # fmt: skip


def plant(actuator: TriangleCylinderActuator, lib):
    """The plant's cylinder; ``q -> (x, dx/dq)`` without the floor (the plant never reaches a folded
    triangle)."""
    m, closed = actuator.mount, actuator.cylinder.closed_length

    def position(q):
        length, jacobian = pin_distance(m.a, m.b, q + m.phi0, lib)
        return length - closed, jacobian

    return cylinder_actuator.plant_part(actuator, position)


def max_rate(actuator: TriangleCylinderActuator, link) -> float:
    """Largest |dL/dq| over the joint range (65 samples; VDC_NOTES sec. 6)."""
    m, limits = actuator.mount, link.joint.limits
    rates = []
    for i in range(65):
        angle = limits.lower + (limits.upper - limits.lower) * i / 64 + m.phi0
        _, jacobian = pin_distance(m.a, m.b, angle, PYTHON_MATH, floor=1e-300)
        rates.append(abs(jacobian))
    return max(rates)


KIND = cylinder_actuator.kind(
    "triangle_cylinder", TriangleCylinderActuator, Transmission(params, motion),
    "valve-controlled cylinder through a triangle mechanism on a revolute joint (lift, tilt)",
    "revolute", check, plant, max_rate,
)  # fmt: skip
