"""Rack and pinion with a hydraulic rack driving a revolute joint (the slew of P-II).

``x = stroke/2 + u_p q``; the rack body's required force is part of the actuator (P-II eq. 36).
"""

from __future__ import annotations

from typing import Annotated, Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds import cylinder_actuator
from vdc_compose.kinds.backlash import BacklashInverse
from vdc_compose.kinds.cylinder_actuator import CylinderActuatorBase, Transmission
from vdc_compose.kinds.hydraulic_cylinder import PistonMotion
from vdc_compose.kinds.model import NONNEGATIVE, POSITIVE, Param
from vdc_compose.variant.plausible import GRAMS, MM, PlausibleRange
from vdc_compose.variant.schema import NonNegative, Positive


class RackAndPinionActuator(CylinderActuatorBase):
    """Revolute joint driven by a rack-and-pinion with a hydraulic rack (P-II)."""

    kind: Literal["rack_and_pinion"]
    gear_ratio: Annotated[Positive, PlausibleRange(1.0e-3, 1.0, "m/rad", (MM,))] = Field(
        description="u_p: rack travel per pinion angle [m/rad]"
    )
    rack_mass: Annotated[NonNegative, PlausibleRange(0.0, 5_000.0, "kg", (GRAMS,))] = Field(
        0.0, description="moving rack + piston mass [kg]"
    )
    backlash: BacklashInverse | None = Field(None, description="adaptive backlash inverse (P-II)")


def params(act: RackAndPinionActuator) -> list[Param]:
    return [
        Param("gear_ratio", (act.gear_ratio,), "m/rad", "u_p: rack travel per pinion angle", requires=POSITIVE),
        Param("rack_mass", (act.rack_mass,), "kg", "moving rack and piston mass", requires=NONNEGATIVE),
        Param("rack_velocity_gain", (5.0,), "N s/m", "K of the rack body's required force",
              requires=POSITIVE),
    ]


def motion(sym: dict[str, ca.SX]) -> PistonMotion:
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


def check(variant, k: int, actuator: RackAndPinionActuator, link) -> None:
    """Zero angle at mid-stroke: the rack must stay strictly inside the stroke over the range."""
    cylinder_actuator.check_mid_stroke(k, actuator, link, "rack")


KIND = cylinder_actuator.kind(
    "rack_and_pinion", RackAndPinionActuator, Transmission(params, motion),
    "rack and pinion with a hydraulic rack on a revolute joint (slew), optional adaptive backlash inverse",
    "revolute", check, cylinder_actuator.mid_stroke_plant, lambda actuator, link: actuator.gear_ratio,
)  # fmt: skip
