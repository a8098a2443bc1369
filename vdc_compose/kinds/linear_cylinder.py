"""Cylinder driving a prismatic joint directly: ``x = q + offset``."""

from __future__ import annotations

from typing import Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds import cylinder_actuator
from vdc_compose.kinds.cylinder_actuator import CylinderActuatorBase, Transmission
from vdc_compose.kinds.hydraulic_cylinder import PistonMotion
from vdc_compose.kinds.model import Param
from vdc_compose.variant.schema import Real


class LinearCylinderActuator(CylinderActuatorBase):
    """Prismatic joint driven directly by a cylinder (x = joint coordinate + offset)."""

    kind: Literal["linear_cylinder"]
    offset: Real = Field(0.0, description="piston position x at joint coordinate 0 [m]")


def params(act: LinearCylinderActuator) -> list[Param]:
    return [Param("offset", (act.offset,), "m", "piston position at joint coordinate 0")]


def motion(sym: dict[str, ca.SX]) -> PistonMotion:
    return PistonMotion(
        x=sym["offset"] + sym["q"], dx=sym["dq"], dx_r=sym["dq_r"], f_cr=sym["tau_r"],
        singular=ca.SX(0),
    )  # fmt: skip


def check(variant, k: int, actuator: LinearCylinderActuator, link) -> None:
    """The piston must stay inside the stroke over the joint range."""
    cylinder_actuator.check_direct_stroke(variant, k, actuator, link)


def plant(actuator: LinearCylinderActuator, lib):
    """The plant's ``q -> (x, dx/dq)``."""
    return cylinder_actuator.plant_part(actuator, lambda q: (actuator.offset + q, lib.constant(1.0)))


KIND = cylinder_actuator.kind(
    "linear_cylinder", LinearCylinderActuator, Transmission(params, motion),
    "valve-controlled cylinder driving a prismatic joint directly (telescope)",
    "prismatic", check, plant,
)  # fmt: skip
