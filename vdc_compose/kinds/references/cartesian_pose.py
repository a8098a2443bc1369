"""6-DOF TCP pose reference law: ``qdot_r = J^-1 [xdot_d + Lambda (x_d - x); w_d + Lambda_o e_o]``.

Position and orientation over exactly six actuated joints (arm 3 + spherical wrist 3).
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
from vdc_compose.kinds.references.tcp import AXES, add_tcp_kernel, build_on_path, carrier_path, tcp_pose
from vdc_compose.kinds.rigid_link import REFERENCES, Link
from vdc_compose.symbolic.spatial import rot_rpy, skew
from vdc_compose.variant.schema import Model, Name, Positive, Vec3


class CartesianPoseReference(Model):
    """6-DOF tool pose: position ``x_d.tcp.*`` and orientation ``rpy_d.tcp.*`` with the desired
    angular velocity ``w_d.tcp.*`` (base frame). ``xdot_r = xdot_d + Lambda (x_d - x)``,
    ``w_r = w_d + Lambda_o e_o`` with ``e_o = vee(R_d R^T - R R_d^T) / 2`` (sin of the error
    angle times its axis), and ``qdot_r = J^-1 [xdot_r; w_r]`` over exactly six actuated
    joints (arm 3 + wrist 3: square). An extension of P-I eqs. 27-29 to orientation; P-IV
    itself commands the wrist in joint space."""

    kind: Literal["cartesian_pose"]
    tcp_link: Name = Field(description="link (or the tool object) that carries the TCP frame")
    tcp_offset: Vec3 = Field((0.0, 0.0, 0.0), description="TCP in the frame of tcp_link [m]")
    gain: Positive = Field(6.0, description="Lambda of the position feedback [1/s]")
    orientation_gain: Positive = Field(6.0, description="Lambda_o of the orientation feedback [1/s]")
    singularity_floor: Positive = Field(
        1.0e-4, description="|det J| below which the inverse is damped and the status bit set [m^3]"
    )


RPY = ("roll", "pitch", "yaw")
POSE_JOINTS = 6


def build(reference: CartesianPoseReference, ctx: BuildContext) -> SubsystemModel:
    """The law on the joints of the TCP path; the joints off it stay joint space."""
    return build_on_path(reference, ctx, "cartesian_pose_reference", _pose_path, _add_pose)


def _pose_path(variant, links: tuple[Link, ...]) -> list[Link]:
    """Links from the base to the TCP carrier; exactly six actuated joints, none passive."""
    path = carrier_path(variant, links)
    joints = [link.joint.name for link in path]
    if any(link.joint.passive for link in path) or len(path) != POSE_JOINTS:
        raise EntryError(("reference", "tcp_link"),
                            f"a 6-DOF pose needs exactly {POSE_JOINTS} actuated joints and no passive one "
                            f"between the base and the TCP, found {len(path)} ({', '.join(joints)})")  # fmt: skip
    if variant.base.kind != "fixed":
        raise EntryError(("base", "kind"), "the 6-DOF pose reference is implemented for a fixed base")
    return path


def _vee(m: ca.SX) -> ca.SX:
    """The vector of the skew-symmetric part of a 3x3 matrix."""
    return ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]) / 2


def orientation_error(rotation: ca.SX, desired: ca.SX) -> ca.SX:
    """``e_o = vee(R_d R^T - R R_d^T) / 2 = sin(angle) axis`` of the error rotation R_d R^T
    (base frame); zero when R = R_d, and ``e_o = delta`` to first order for R_d = exp(delta x) R."""
    return _vee(desired @ rotation.T)


def _add_pose(model: ModelBuilder, variant, reference: CartesianPoseReference, path: list[Link], prefix: str) -> None:
    n = len(path)
    joints = [link.joint.name for link in path]
    tool = variant.tool if variant.tool is not None and reference.tcp_link == variant.tool.name else None
    for axis in AXES:
        model.references += [
            Signal(f"x_d.tcp.{axis}", "m", f"desired TCP position, base {axis}"),
            Signal(f"dx_d.tcp.{axis}", "m/s", f"desired TCP velocity, base {axis}"),
            Signal(f"ddx_d.tcp.{axis}", "m/s^2", f"desired TCP acceleration, base {axis}"),
        ]
    model.references += [Signal(f"rpy_d.tcp.{a}", "rad", f"desired TCP orientation, {a} about fixed base axes "
                                "(R_d = Rz(yaw) Ry(pitch) Rx(roll))") for a in RPY]  # fmt: skip
    model.references += [Signal(f"w_d.tcp.{a}", "rad/s", f"desired TCP angular velocity, base {a}") for a in AXES]
    model.references += [Signal(f"dw_d.tcp.{a}", "rad/s^2", f"desired TCP angular acceleration, base {a}")
                         for a in AXES]  # fmt: skip
    model.params += [
        Param("tcp_gain", (reference.gain,), "1/s", "Lambda of xdot_r = xdot_d + Lambda (x_d - x)", requires=POSITIVE),
        Param("tcp_orientation_gain", (reference.orientation_gain,), "1/s", "Lambda_o of w_r = w_d + Lambda_o e_o",
              requires=POSITIVE),
        Param("tcp_offset", tuple(reference.tcp_offset), "m", f"TCP in the frame of {reference.tcp_link}"),
        Param("tcp_singularity_floor", (reference.singularity_floor,), "m^3",
              "|det J| below which the inverse is damped (status bit denominator)", requires=POSITIVE),
    ]  # fmt: skip
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    x_d, dx_d, ddx_d = ca.SX.sym("x_d", 3), ca.SX.sym("dx_d", 3), ca.SX.sym("ddx_d", 3)
    rpy_d, w_d, dw_d = ca.SX.sym("rpy_d", 3), ca.SX.sym("w_d", 3), ca.SX.sym("dw_d", 3)
    rotations = [ca.SX.sym(f"origin_rotation_{j}", 9) for j in joints]
    translations = [ca.SX.sym(f"origin_translation_{j}", 3) for j in joints]
    gain, orientation_gain = ca.SX.sym("tcp_gain"), ca.SX.sym("tcp_orientation_gain")
    offset, floor = ca.SX.sym("tcp_offset", 3), ca.SX.sym("tcp_singularity_floor")
    tail = (ca.SX.sym("tool_rotation", 9), ca.SX.sym("tool_translation", 3)) if tool is not None else None
    rotation, x = tcp_pose(path, q, rotations, translations, offset, tail)
    desired = ca.SX.sym("desired_rotation", 3, 3)  # R_d, replaced by R(rpy_d) below
    # Geometric Jacobian: linear rows d x / d q, angular rows vee(dR/dq_i R^T).
    jac_v = ca.jacobian(x, q)
    d_rotation = ca.jacobian(ca.vec(rotation), q)
    jac_w = ca.horzcat(*[_vee(ca.reshape(d_rotation[:, i], 3, 3) @ rotation.T) for i in range(n)])
    jac = ca.vertcat(jac_v, jac_w)
    twist_r = ca.vertcat(dx_d + gain * (x_d - x), w_d + orientation_gain * orientation_error(rotation, desired))
    det = ca.det(jac)
    singular = ca.fabs(det) < floor
    # Square inverse; near a singularity (|det J| < floor) damped least squares instead, so the
    # required velocity stays finite (and the status bit says so).
    damping = ca.if_else(singular, floor, 0)
    dq_r = ca.if_else(singular, ca.solve(jac.T @ jac + damping * ca.SX.eye(n), jac.T @ twist_r),
                      ca.solve(jac, twist_r))  # fmt: skip
    # Analytic derivative along the measured joint velocities and the reference motion,
    # with dR_d/dt = (w_d x) R_d.
    ddq_r = ca.jtimes(dq_r, ca.vertcat(q, x_d, dx_d, ca.vec(desired), w_d),
                      ca.vertcat(dq, dx_d, ddx_d, ca.vec(skew(w_d) @ desired), dw_d))  # fmt: skip
    actual = rot_rpy(rpy_d)
    dq_r, ddq_r = (ca.substitute(e, ca.vec(desired), ca.vec(actual)) for e in (dq_r, ddq_r))
    error = ca.substitute(orientation_error(rotation, desired), ca.vec(desired), ca.vec(actual))
    inputs = [("q", q), ("dq", dq), ("x_d", x_d), ("dx_d", dx_d), ("ddx_d", ddx_d), ("rpy_d", rpy_d),
              ("w_d", w_d), ("dw_d", dw_d),
              *[(f"origin_rotation_{j}", r) for j, r in zip(joints, rotations)],
              *[(f"origin_translation_{j}", t) for j, t in zip(joints, translations)],
              ("tcp_gain", gain), ("tcp_orientation_gain", orientation_gain), ("tcp_offset", offset),
              ("tcp_singularity_floor", floor)]  # fmt: skip
    if tool is not None:
        inputs += [("tool_rotation", tail[0]), ("tool_translation", tail[1])]
    outputs = [("dq_r", dq_r), ("ddq_r", ddq_r), ("tcp_position", x), ("orientation_error", error),
               ("singular", singular)]  # fmt: skip
    function = kernel_function(f"{prefix}_{REFERENCES}_pose", [v for _, v in inputs], [v for _, v in outputs],
                               [k for k, _ in inputs], [k for k, _ in outputs])  # fmt: skip
    model.gathers = [
        (ref_buffer(REFERENCES, "tcp_q", n), [ref_signal("sensor", f"q.{j}") for j in joints]),
        (ref_buffer(REFERENCES, "tcp_dq", n), [ref_signal("sensor", f"dq.{j}") for j in joints]),
        *[(ref_buffer(REFERENCES, f"tcp_{name}", 3), [ref_signal("reference", f"{name}.tcp.{a}") for a in AXES])
          for name in ("x_d", "dx_d", "ddx_d", "w_d", "dw_d")],
        (ref_buffer(REFERENCES, "tcp_rpy_d", 3), [ref_signal("reference", f"rpy_d.tcp.{a}") for a in RPY]),
    ]  # fmt: skip
    args = (
        ref_buffer(REFERENCES, "tcp_q", n), ref_buffer(REFERENCES, "tcp_dq", n),
        ref_buffer(REFERENCES, "tcp_x_d", 3), ref_buffer(REFERENCES, "tcp_dx_d", 3),
        ref_buffer(REFERENCES, "tcp_ddx_d", 3), ref_buffer(REFERENCES, "tcp_rpy_d", 3),
        ref_buffer(REFERENCES, "tcp_w_d", 3), ref_buffer(REFERENCES, "tcp_dw_d", 3),
        *[ref_param(link.name, "origin_rotation", 9) for link in path],
        *[ref_param(link.name, "origin_translation", 3) for link in path],
        ref_param(REFERENCES, "tcp_gain"), ref_param(REFERENCES, "tcp_orientation_gain"),
        ref_param(REFERENCES, "tcp_offset", 3), ref_param(REFERENCES, "tcp_singularity_floor"),
        *([ref_param(tool.name, "origin_rotation", 9), ref_param(tool.name, "origin_translation", 3)]
          if tool is not None else []),
    )  # fmt: skip
    results = (ref_buffer(REFERENCES, "tcp_dq_r", n), ref_buffer(REFERENCES, "tcp_ddq_r", n),
               ref_buffer(REFERENCES, "tcp_position", 3), ref_buffer(REFERENCES, "tcp_orientation_error", 3),
               ref_buffer(REFERENCES, "tcp_singular"))  # fmt: skip
    add_tcp_kernel(model, Kernel("reference", function, args, results), joints)
    for i, axis in enumerate(AXES):
        model.outputs.append(OutputCopy(Signal(f"x.tcp.{axis}", "m", f"TCP position (model), base {axis}"),
                                        ref_buffer(REFERENCES, "tcp_position", 3), i))  # fmt: skip
        error = Signal(f"e_o.tcp.{axis}", "1", f"orientation error e_o (sin angle x axis), base {axis}")
        model.outputs.append(OutputCopy(error, ref_buffer(REFERENCES, "tcp_orientation_error", 3), i))


POSE_EXAMPLE = """\
# The wrist variant with its gripper commanded as a 6-DOF pose (no shipped variant uses the law).
include: hiab033_wrist.yaml
name: example_pose
reference: {kind: cartesian_pose, tcp_link: gripper, tcp_offset: [0.3, 0.0, 0.0]}
"""


KIND = Kind("cartesian_pose_reference", "reference", "6-DOF TCP pose: position and orientation over "
            "six actuated joints (square inverse)", build, ledger, schema=CartesianPoseReference,
            tag="cartesian_pose", example=POSE_EXAMPLE)  # fmt: skip
