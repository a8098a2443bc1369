"""Fixed base: the SOG root. ``V = V_r = dV_r/dt = 0``, so its cut's VPF is zero."""

from __future__ import annotations

import casadi as ca

from vdc_compose.subsystems.protocol import Kernel, Param, SubsystemModel, ref_buffer, ref_param
from vdc_compose.variant.schema import FixedBase

KINEMATIC_BUFFERS = (("V", 6), ("V_r", 6), ("dV_r", 6), ("g_up", 3))


def build(base: FixedBase, prefix: str) -> SubsystemModel:
    gravity = ca.SX.sym("gravity", 3)
    zero = ca.SX.zeros(6)
    function = ca.Function(
        f"{prefix}_{base.name}_forward",
        [gravity],
        [zero, zero, zero, -gravity],  # VDC_NOTES sec. 2: gravity enters with g pointing up
        ["gravity"],
        [name for name, _ in KINEMATIC_BUFFERS],
    )
    model = SubsystemModel(base.name, "fixed_base")
    model.params.append(
        Param("gravity", tuple(base.gravity), "m/s^2", "gravitational acceleration, base frame")
    )
    model.kernels.append(
        Kernel(
            "forward",
            function,
            (ref_param(base.name, "gravity", 3),),
            tuple(ref_buffer(base.name, name, size) for name, size in KINEMATIC_BUFFERS),
        )
    )
    return model
