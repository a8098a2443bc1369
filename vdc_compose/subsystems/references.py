"""Required joint velocities: the variant's reference law, one kernel per joint.

Joint space (VDC_NOTES section 3): ``qdot_r = qdot_d + lambda (q_d - q)`` and its time
derivative along the measured motion, ``qddot_r = qddot_d + lambda (qdot_d - qdot)``.
The links and actuators read ``dq_r_<joint>`` and ``ddq_r_<joint>`` from here, so a
different law (Cartesian, anti-sway) changes this file only, never a link's kernels.
"""

from __future__ import annotations

import casadi as ca

from vdc_compose.subsystems.protocol import (
    Kernel,
    Param,
    Signal,
    SubsystemModel,
    ref_buffer,
    ref_param,
    ref_signal,
)
from vdc_compose.subsystems.rigid_link import REFERENCES, joint_units
from vdc_compose.variant.schema import Link


def build(links: tuple[Link, ...], prefix: str) -> SubsystemModel:
    model = SubsystemModel(REFERENCES, "joint_space_reference")
    for link in links:
        joint = link.joint.name
        q_unit, dq_unit, ddq_unit, _ = joint_units(link)
        model.references += [
            Signal(f"q_d.{joint}", q_unit, f"desired position of joint {joint}"),
            Signal(f"dq_d.{joint}", dq_unit, f"desired velocity of joint {joint}"),
            Signal(f"ddq_d.{joint}", ddq_unit, f"desired acceleration of joint {joint}"),
        ]
        model.params.append(Param(f"lambda_{joint}", (link.joint.required_velocity_gain,), "1/s",
                                  f"lambda of joint {joint}: qdot_r = qdot_d + lambda (q_d - q)"))  # fmt: skip
        model.kernels.append(_joint_space_kernel(joint, prefix))
    return model


def _joint_space_kernel(joint: str, prefix: str) -> Kernel:
    q, dq = ca.SX.sym("q"), ca.SX.sym("dq")
    q_d, dq_d, ddq_d = ca.SX.sym("q_d"), ca.SX.sym("dq_d"), ca.SX.sym("ddq_d")
    lam = ca.SX.sym("lambda")
    dq_r = dq_d + lam * (q_d - q)
    ddq_r = ddq_d + lam * (dq_d - dq)  # d/dt of dq_r along the measured joint velocity
    function = ca.Function(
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
    """Not a subsystem of the SOG (no VPF): its sufficient conditions only."""
    from vdc_compose.proof_terms import Ledger, condition_positive

    book = Ledger(model.name, model.kind)
    for p in model.params:
        if p.name.startswith("lambda_"):
            book.conditions.append(condition_positive(f"{model.name}: {p.name} > 0", p.default, p.name))
    return book
