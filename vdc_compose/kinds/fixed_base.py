"""Fixed base: the SOG root. ``V = V_r = dV_r/dt = 0``, so its cut's VPF is zero."""

from __future__ import annotations

from typing import Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds.model import Kernel, ModelBuilder, Param, SubsystemModel, kernel_function, ref_buffer, ref_param
from vdc_compose.kinds.protocol import Kind
from vdc_compose.variant.schema import Model, Name, Vec3


class FixedBase(Model):
    kind: Literal["fixed"] = "fixed"
    name: Name = "base"
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="gravitational acceleration, base frame [m/s^2]")


KINEMATIC_BUFFERS = (("V", 6), ("V_r", 6), ("dV_r", 6), ("g_up", 3))


def build(base: FixedBase, prefix: str) -> SubsystemModel:
    gravity = ca.SX.sym("gravity", 3)
    zero = ca.SX.zeros(6)
    function = kernel_function(
        f"{prefix}_{base.name}_forward",
        [gravity],
        [zero, zero, zero, -gravity],  # VDC_NOTES sec. 2: gravity enters with g pointing up
        ["gravity"],
        [name for name, _ in KINEMATIC_BUFFERS],
    )
    model = ModelBuilder(base.name, "fixed_base")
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
    return model.freeze()


def ledger(ctx, node):
    """The fixed base is the SOG root: ``V_r = V = 0``, so the VPF it drives is zero."""
    return root_ledger(ctx, node, "fixed_base", "fixed base V_r - V = 0")


def root_ledger(ctx, node, kind: str, boundary: str):
    """Ledger of an SOG root whose velocity error is identically zero (a boundary).

    Its terms are the driving side of each cut to its children (``-p + port``); they
    vanish because ``V_r - V`` at the root is a structural zero of its own kernel.
    """
    from vdc_compose.proof_terms import Identity, Ledger, call, identity_function, symbols_for

    book = Ledger(node.name, kind)
    forward = ctx.kernel(node.name, "forward")
    sym = symbols_for(forward, node.name)
    out = call(forward, sym)
    book.identities.append(Identity(
        f"{node.name}: {boundary}, so p = e^T (F_r - F) = 0 at its cuts",
        identity_function(f"{node.name}_boundary", list(sym.values()), out["V_r"] - out["V"], ca.DM.ones(6)),
        ctx.sampler(list(sym.values()), node.name)))  # fmt: skip
    for cut in ctx.child_cuts(node.name):
        book.terms += ctx.driving_terms(cut)
        book.identities.append(ctx.cut_identity(cut))
        book.boundary.append(f"{cut.name}: driving side is the {kind.replace('_', ' ')} ({boundary}): "
                             f"p[{cut.name}] - port[port_{cut.joint}] = 0")  # fmt: skip
    return book


KIND = Kind("fixed_base", "base", "fixed base: the SOG root, V = V_r = 0, gravity as a parameter",
            lambda base, ctx: build(base, ctx.prefix), ledger, schema=FixedBase, tag="fixed",
            pictures={"fixed_base": ("#d9d9d9", "box", False, "fixed base")})
