"""Joint-space reference law (VDC_NOTES section 3): ``qdot_r = qdot_d + lambda (q_d - q)``.

Its time derivative along the measured motion, ``qddot_r = qddot_d + lambda (qdot_d - qdot)``;
the other laws use it for the joints off their TCP path.
"""

from __future__ import annotations

from typing import Literal

import casadi as ca

from vdc_compose.kinds import backlash
from vdc_compose.kinds.model import (
    POSITIVE,
    Kernel,
    ModelBuilder,
    Param,
    Signal,
    SubsystemModel,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
)
from vdc_compose.kinds.protocol import BuildContext, Kind
from vdc_compose.kinds.rigid_link import REFERENCES, Link, joint_units
from vdc_compose.variant.schema import Model


class JointSpaceReference(Model):
    """Every joint follows its own reference ``q_d.<joint>`` (VDC_NOTES section 3)."""

    kind: Literal["joint_space"] = "joint_space"


def build(reference: JointSpaceReference, ctx: BuildContext) -> SubsystemModel:
    """Every joint follows its own reference (VDC_NOTES section 3)."""
    model = ModelBuilder(REFERENCES, "joint_space_reference")
    add_joint_references(model, list(ctx.sog.links_root_to_leaf()), ctx)
    return model.freeze()


def add_joint_references(model: ModelBuilder, joint_space: list[Link], ctx: BuildContext) -> None:
    """Joint-space required velocities of ``joint_space`` (every link, or those off a TCP path): the
    joint's own reference law, through its actuator's backlash inverse where it declares one, or the
    joint reference its actuator kind supplies (the HSEA's impedance law)."""
    variant, prefix = ctx.variant, ctx.prefix
    inverses = {a.joint: a.backlash for a in variant.actuators if getattr(a, "backlash", None) is not None}
    own_reference = {a.joint: a for a in variant.actuators if ctx.kind_of(a).joint_reference is not None}
    for link in joint_space:
        if link.joint.passive:
            continue  # no reference: its required velocity is its measured one (rigid_link)
        joint = link.joint.name
        if joint in own_reference:  # e.g. the HSEA load: impedance law of P-VI eq. 37
            actuator = own_reference[joint]
            part = ctx.kind_of(actuator).joint_reference(link, actuator, ctx)
            if part is not None:
                model.merge(part)
                continue
        q_unit, dq_unit, ddq_unit, _ = joint_units(link)
        model.references += [
            Signal(f"q_d.{joint}", q_unit, f"desired position of joint {joint}"),
            Signal(f"dq_d.{joint}", dq_unit, f"desired velocity of joint {joint}"),
            Signal(f"ddq_d.{joint}", ddq_unit, f"desired acceleration of joint {joint}"),
        ]
        model.params.append(Param(f"lambda_{joint}", (link.joint.required_velocity_gain,), "1/s",
                                  f"lambda of joint {joint}: qdot_r = qdot_d + lambda (q_d - q)",
                                        requires=POSITIVE))  # fmt: skip
        if joint in inverses:
            backlash.add_backlash(model, joint, inverses[joint], prefix, 1.0 / variant.control.rate_hz)
        else:
            model.kernels.append(_joint_space_kernel(joint, prefix))


def _joint_space_kernel(joint: str, prefix: str) -> Kernel:
    q, dq = ca.SX.sym("q"), ca.SX.sym("dq")
    q_d, dq_d, ddq_d = ca.SX.sym("q_d"), ca.SX.sym("dq_d"), ca.SX.sym("ddq_d")
    lam = ca.SX.sym("lambda")
    dq_r = dq_d + lam * (q_d - q)
    ddq_r = ddq_d + lam * (dq_d - dq)  # d/dt of dq_r along the measured joint velocity
    function = kernel_function(
        f"{prefix}_{REFERENCES}_{joint}", [q, dq, q_d, dq_d, ddq_d, lam], [dq_r, ddq_r],
        ["q", "dq", "q_d", "dq_d", "ddq_d", "lambda"], ["dq_r", "ddq_r"],
    )  # fmt: skip
    args = (
        ref_signal("sensor", f"q.{joint}"), ref_signal("sensor", f"dq.{joint}"),
        ref_signal("reference", f"q_d.{joint}"), ref_signal("reference", f"dq_d.{joint}"),
        ref_signal("reference", f"ddq_d.{joint}"), ref_param(REFERENCES, f"lambda_{joint}"),
    )  # fmt: skip
    results = (ref_buffer(REFERENCES, f"dq_r_{joint}"), ref_buffer(REFERENCES, f"ddq_r_{joint}"))
    return Kernel("reference", function, args, results)


def ledger(ctx, model):
    """Not a subsystem of the SOG (no VPF): its sufficient conditions only (every reference law's)."""
    from vdc_compose.proof_terms import Ledger

    book = Ledger(model.name, model.kind)  # lambda > 0, bounds: the requirements (the prover)
    book.identities += backlash.projection_identities(ctx, model)
    return book


KIND = Kind("joint_space_reference", "reference", "joint-space references q_d.<joint> for every joint "
            "(VDC_NOTES section 3), with the adaptive backlash inverse where an actuator declares one",
            build, ledger, schema=JointSpaceReference, tag="joint_space")  # fmt: skip
