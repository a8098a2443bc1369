"""Helical-gear hydraulic rotary actuator driving a revolute joint (P-IV): ``xdot_c = u qdot``."""

from __future__ import annotations

from typing import Annotated, Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds import cylinder_actuator
from vdc_compose.kinds.backlash import BacklashInverse
from vdc_compose.kinds.cylinder_actuator import CylinderActuatorBase, Transmission
from vdc_compose.kinds.hydraulic_cylinder import PistonMotion
from vdc_compose.kinds.model import POSITIVE, Param
from vdc_compose.variant.plausible import MM, PlausibleRange
from vdc_compose.variant.schema import Positive


class HelicalRotaryActuator(CylinderActuatorBase):
    """Revolute joint driven by a helical-gear hydraulic rotary actuator (P-IV): a symmetric
    piston whose axial travel a helical spline turns into shaft rotation.

    ``xdot_c = u qdot`` (P-IV eqs. 12-14, 34-36) and ``f_cr = tau_r / u`` (eqs. 27-29,
    55-57), i.e. output torque = piston force x u with ``u = lead / (2 pi)``; zero angle
    at mid-stroke. Gear friction is carried by the piston friction model (adapted).
    """

    kind: Literal["helical_rotary"]
    gear_ratio: Annotated[Positive, PlausibleRange(1.0e-3, 1.0, "m/rad", (MM,))] = Field(
        description="u_i = helix lead / (2 pi): piston travel per output angle [m/rad]"
    )
    backlash: BacklashInverse | None = Field(None, description="adaptive backlash inverse (P-IV sec. 4.5)")


def params(act: HelicalRotaryActuator) -> list[Param]:
    return [Param("gear_ratio", (act.gear_ratio,), "m/rad", "u_i = helix lead / (2 pi): piston travel per angle",
                  requires=POSITIVE)]


def motion(sym: dict[str, ca.SX]) -> PistonMotion:
    """Helical gear (P-IV): ``xdot_c = u qdot`` (eqs. 12-14, 34-36), ``f_cr = tau_r / u``
    (eqs. 55-57; no piston-mass term there), zero angle at mid-stroke."""
    u = sym["gear_ratio"]
    return PistonMotion(
        x=sym["stroke"] / 2 + u * sym["q"], dx=u * sym["dq"], dx_r=u * sym["dq_r"], f_cr=sym["tau_r"] / u,
        singular=ca.SX(0),
    )  # fmt: skip


def check(variant, k: int, actuator: HelicalRotaryActuator, link) -> None:
    """Zero angle at mid-stroke: the piston must stay strictly inside the stroke over the range."""
    cylinder_actuator.check_mid_stroke(k, actuator, link, "piston")


KIND = cylinder_actuator.kind(
    "helical_rotary", HelicalRotaryActuator, Transmission(params, motion),
    "helical-gear hydraulic rotary actuator on a revolute joint (P-IV wrist), optional backlash inverse",
    "revolute", check, cylinder_actuator.mid_stroke_plant, lambda actuator, link: actuator.gear_ratio,
)  # fmt: skip
