"""Cartesian TCP reference law (P-I eqs. 27-30): ``qdot_r = J_W^+ (xdot_d + Lambda (x_d - x))``.

The weighted pseudo-inverse over the actuated joints of the TCP path, with the anti-sway
required velocity of P-I eq. 30 for passive joints on it.
"""

from __future__ import annotations

from typing import Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds.model import (
    POSITIVE,
    Kernel,
    ModelBuilder,
    OutputCopy,
    Param,
    Signal,
    SubsystemModel,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
)
from vdc_compose.kinds.protocol import BuildContext, EntryError, Kind
from vdc_compose.kinds.references.joint_space import ledger
from vdc_compose.kinds.references.tcp import AXES, add_tcp_kernel, adjugate3, build_on_path, carrier_path, tcp_position
from vdc_compose.kinds.rigid_link import REFERENCES, Link
from vdc_compose.symbolic.spatial import rot_rpy, skew
from vdc_compose.variant.schema import Model, Name, Positive, Vec3


class CartesianTcpReference(Model):
    """The tool-centre point follows ``x_d.tcp.*``; the joints on its path get
    ``qdot_r = J_W^+ (xdot_d + Lambda (x_d - x))``, ``J_W^+ = W^-1 J^T (J W^-1 J^T)^-1``
    (P-I eqs. 27-29). Joints off the path keep joint-space references."""

    kind: Literal["cartesian_tcp"]
    tcp_link: Name = Field(
        description="link (or the tool object) that carries the tool-centre point; passive joints on "
        "its path get the anti-sway required velocity qdot_r = lambda (0 - q) of P-I eq. 30"
    )
    tcp_offset: Vec3 = Field((0.0, 0.0, 0.0), description="TCP in the frame of tcp_link [m]")
    gain: Positive = Field(6.0, description="Lambda of the Cartesian position feedback [1/s]")
    weights: dict[Name, Positive] = Field(
        default_factory=dict, description="joint name -> weight in W (default 1); heavier moves less"
    )
    singularity_floor: Positive = Field(1.0e-8, description="smallest det(J W^-1 J^T) used in the inverse [m^6]")
    sway_gain: Positive = Field(
        13.0,
        description="anti-sway lambda of P-I eq. 30 (lambda_61 = lambda_63 = 13) for passive joints "
        "on the TCP path, on the tool's horizontal offset from the vertical through the first one [1/s]",
    )


def build(reference: CartesianTcpReference, ctx: BuildContext) -> SubsystemModel:
    """The law on the joints of the TCP path; the joints off it stay joint space."""
    return build_on_path(reference, ctx, "cartesian_tcp_reference", _tcp_path, _add_tcp)


def _tcp_path(variant, links: tuple[Link, ...]) -> list[Link]:
    """Links from the base to the TCP link (or the tool's parent), root first; validated for
    a 3-D task: at least three actuated joints on the path."""
    reference = variant.reference
    path = carrier_path(variant, links)
    joints = [link.joint.name for link in path]
    active = [link.joint.name for link in path if not link.joint.passive]
    for joint in reference.weights:
        if joint not in active:
            raise EntryError(("reference", "weights", joint),
                                f"'{joint}' is not an actuated joint between the base and the TCP "
                                f"({', '.join(active)})")  # fmt: skip
    if len(active) < 3:
        raise EntryError(("reference", "tcp_link"),
                            f"a 3-D TCP position needs at least 3 actuated joints on its path, found "
                            f"{len(active)} ({', '.join(joints)})")  # fmt: skip
    return path


def _add_tcp(model: ModelBuilder, variant, reference: CartesianTcpReference, path: list[Link], prefix: str) -> None:
    n = len(path)
    joints = [link.joint.name for link in path]
    active = [i for i, link in enumerate(path) if not link.joint.passive]
    passive = [i for i, link in enumerate(path) if link.joint.passive]
    active_joints = [joints[i] for i in active]
    tool = variant.tool if variant.tool is not None and reference.tcp_link == variant.tool.name else None
    frame = "inertial" if variant.base.kind == "floating" else "base"
    for axis in AXES:
        model.references += [
            Signal(f"x_d.tcp.{axis}", "m", f"desired TCP position, {frame} {axis}"),
            Signal(f"dx_d.tcp.{axis}", "m/s", f"desired TCP velocity, {frame} {axis}"),
            Signal(f"ddx_d.tcp.{axis}", "m/s^2", f"desired TCP acceleration, {frame} {axis}"),
        ]
    model.params += [
        Param("tcp_gain", (reference.gain,), "1/s", "Lambda of xdot_r = xdot_d + Lambda (x_d - x)", requires=POSITIVE),
        Param("tcp_weights", tuple(float(reference.weights.get(j, 1.0)) for j in active_joints), "1",
              f"diagonal of W over joints {', '.join(active_joints)}", requires=POSITIVE),
        Param("tcp_offset", tuple(reference.tcp_offset), "m", f"TCP in the frame of {reference.tcp_link}"),
        Param("tcp_singularity_floor", (reference.singularity_floor,), "m^6",
              "smallest det(J W^-1 J^T) used in the inverse", requires=POSITIVE),
    ]  # fmt: skip
    if passive:
        if variant.base.kind != "fixed":
            raise EntryError(("base", "kind"),
                                "anti-sway through passive joints is implemented for a fixed base only")  # fmt: skip
        model.params.append(Param("tcp_sway_gain", (reference.sway_gain,), "1/s",
                                  "anti-sway gain lambda of P-I eq. 30, on the tool's horizontal offset",
                                        requires=POSITIVE))  # fmt: skip
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    x_d, dx_d, ddx_d = ca.SX.sym("x_d", 3), ca.SX.sym("dx_d", 3), ca.SX.sym("ddx_d", 3)
    rotations = [ca.SX.sym(f"origin_rotation_{j}", 9) for j in joints]
    translations = [ca.SX.sym(f"origin_translation_{j}", 3) for j in joints]
    gain, weights = ca.SX.sym("tcp_gain"), ca.SX.sym("tcp_weights", len(active))
    offset, floor = ca.SX.sym("tcp_offset", 3), ca.SX.sym("tcp_singularity_floor")
    tail = (ca.SX.sym("tool_rotation", 9), ca.SX.sym("tool_translation", 3)) if tool is not None else None
    sway_gain, gravity = ca.SX.sym("tcp_sway_gain"), ca.SX.sym("gravity", 3)
    x = tcp_position(path, q, rotations, translations, offset, tail)  # base frame
    q_active = ca.vertcat(*[q[i] for i in active])
    jac = ca.jacobian(x, q_active)
    w_inv = ca.diag(1 / weights)
    a = jac @ w_inv @ jac.T
    det = ca.det(a)
    singular = det < floor
    a_inv = adjugate3(a) / ca.fmax(det, floor)
    pseudo_inverse = w_inv @ jac.T @ a_inv  # P-I eq. 29
    # Anti-sway (P-I eq. 30): the passive joints should move with qdot_pr = lambda (q_eq - q_p)
    # towards the hanging rest q_eq; the actuated joints supply the rest of the TCP's
    # required velocity, J_a qdot_ar = xdot_r - J_p qdot_pr (P-I eqs. 27-28 with the passive
    # joints at their anti-sway rates). To first order in the sway J_p (q_p - q_eq) is the
    # tool's horizontal offset s from the vertical through the first passive joint, so
    # J_p qdot_pr = -lambda s, which holds for any pose of the arm tip (P-I's q_eq = 0 is
    # the case of a tip frame aligned with gravity). This acts in the arm's required
    # velocities, not in the passive links' own V_r, so no port is touched (rigid_link).
    if passive:
        pivot = tcp_position(path[: passive[0] + 1], q, rotations, translations, ca.SX.zeros(3))
        down = gravity / ca.norm_2(gravity)
        offset_from_vertical = (ca.SX.eye(3) - down @ down.T) @ (x - pivot)
        passive_rate = -sway_gain * offset_from_vertical
    else:
        passive_rate = ca.SX.zeros(3)
    floating = variant.base.kind == "floating"
    base_inputs = []
    if floating:
        # Thesis eqs. 3.3-3.4: references in the inertial frame; the joints supply the TCP
        # velocity relative to the moving base, qdot_r = J^+ (R^T xdot_r - (v_b + w_b x x)).
        base_velocity, base_acceleration = ca.SX.sym("base_velocity", 6), ca.SX.sym("base_acceleration", 6)
        pose = ca.SX.sym("base_pose", 6)
        orientation = ca.SX.sym("orientation", 3, 3)  # ^I R_B, replaced by R(rpy) below
        x_inertial = pose[0:3] + orientation @ x
        dx_r = dx_d + gain * (x_d - x_inertial)
        base_induced = base_velocity[0:3] + ca.cross(base_velocity[3:6], x)
        dq_r = pseudo_inverse @ (orientation.T @ dx_r - base_induced - passive_rate)
        rates = ca.vertcat(dq, dx_d, ddx_d, orientation @ base_velocity[0:3],
                           ca.vec(orientation @ skew(base_velocity[3:6])), base_acceleration)  # fmt: skip
        ddq_r = ca.jtimes(dq_r, ca.vertcat(q, x_d, dx_d, pose[0:3], ca.vec(orientation), base_velocity), rates)
        actual = rot_rpy(pose[3:6])
        dq_r, ddq_r, x_out = (ca.substitute(e, ca.vec(orientation), ca.vec(actual)) for e in (dq_r, ddq_r, x_inertial))
        base_inputs = [("base_velocity", base_velocity), ("base_acceleration", base_acceleration), ("base_pose", pose)]
    else:
        dx_r = dx_d + gain * (x_d - x)  # P-I: Cartesian required velocity
        dq_r = pseudo_inverse @ (dx_r - passive_rate)  # P-I eq. 28
        # Analytic derivative along the measured joint velocities and the reference motion.
        ddq_r = ca.jtimes(dq_r, ca.vertcat(q, x_d, dx_d), ca.vertcat(dq, dx_d, ddx_d))
        x_out = x
    inputs = [("q", q), ("dq", dq), ("x_d", x_d), ("dx_d", dx_d), ("ddx_d", ddx_d),
              *[(f"origin_rotation_{j}", r) for j, r in zip(joints, rotations)],
              *[(f"origin_translation_{j}", t) for j, t in zip(joints, translations)],
              ("tcp_gain", gain), ("tcp_weights", weights), ("tcp_offset", offset),
              ("tcp_singularity_floor", floor), *base_inputs]  # fmt: skip
    if tool is not None:
        inputs += [("tool_rotation", tail[0]), ("tool_translation", tail[1])]
    if passive:
        inputs += [("tcp_sway_gain", sway_gain), ("gravity", gravity)]
    outputs = [("dq_r", dq_r), ("ddq_r", ddq_r), ("tcp_position", x_out), ("singular", singular)]
    function = kernel_function(f"{prefix}_{REFERENCES}_tcp", [v for _, v in inputs], [v for _, v in outputs],
                               [k for k, _ in inputs], [k for k, _ in outputs])  # fmt: skip
    # Vector arguments are gathered by the glue from scalar signals into buffers first.
    model.gathers = [
        (ref_buffer(REFERENCES, "tcp_q", n), [ref_signal("sensor", f"q.{j}") for j in joints]),
        (ref_buffer(REFERENCES, "tcp_dq", n), [ref_signal("sensor", f"dq.{j}") for j in joints]),
        *[(ref_buffer(REFERENCES, f"tcp_{name}", 3), [ref_signal("reference", f"{name}.tcp.{a}") for a in AXES])
          for name in ("x_d", "dx_d", "ddx_d")],
    ]  # fmt: skip
    args = (
        ref_buffer(REFERENCES, "tcp_q", n), ref_buffer(REFERENCES, "tcp_dq", n),
        ref_buffer(REFERENCES, "tcp_x_d", 3), ref_buffer(REFERENCES, "tcp_dx_d", 3),
        ref_buffer(REFERENCES, "tcp_ddx_d", 3),
        *[ref_param(link.name, "origin_rotation", 9) for link in path],
        *[ref_param(link.name, "origin_translation", 3) for link in path],
        ref_param(REFERENCES, "tcp_gain"), ref_param(REFERENCES, "tcp_weights", len(active)),
        ref_param(REFERENCES, "tcp_offset", 3), ref_param(REFERENCES, "tcp_singularity_floor"),
        *([ref_buffer(variant.base.name, "velocity", 6), ref_buffer(variant.base.name, "acceleration", 6),
           ref_buffer(variant.base.name, "pose", 6)] if floating else []),
        *([ref_param(tool.name, "origin_rotation", 9), ref_param(tool.name, "origin_translation", 3)]
          if tool is not None else []),
        *([ref_param(REFERENCES, "tcp_sway_gain"), ref_param(variant.base.name, "gravity", 3)] if passive else []),
    )  # fmt: skip
    m = len(active)
    results = (ref_buffer(REFERENCES, "tcp_dq_r", m), ref_buffer(REFERENCES, "tcp_ddq_r", m),
               ref_buffer(REFERENCES, "tcp_position", 3), ref_buffer(REFERENCES, "tcp_singular"))  # fmt: skip
    add_tcp_kernel(model, Kernel("reference", function, args, results), active_joints)
    for i, axis in enumerate(AXES):
        model.outputs.append(OutputCopy(Signal(f"x.tcp.{axis}", "m", f"TCP position (model), {frame} {axis}"),
                                        ref_buffer(REFERENCES, "tcp_position", 3), i))  # fmt: skip


KIND = Kind("cartesian_tcp_reference", "reference", "Cartesian TCP position through the weighted "
            "pseudo-inverse (P-I eqs. 27-29), anti-sway through passive joints on the path",
            build, ledger, schema=CartesianTcpReference, tag="cartesian_tcp")  # fmt: skip
