"""Required joint velocities: the variant's reference law, one kernel per joint.

Joint space (VDC_NOTES section 3): ``qdot_r = qdot_d + lambda (q_d - q)`` and its time
derivative along the measured motion, ``qddot_r = qddot_d + lambda (qdot_d - qdot)``.
The links and actuators read ``dq_r_<joint>`` and ``ddq_r_<joint>`` from here, so a
different law (Cartesian, anti-sway) changes this file only, never a link's kernels.
"""

from __future__ import annotations

from typing import Literal

import casadi as ca
from pydantic import Field

from vdc_compose.kinds import adaptation
from vdc_compose.kinds.model import (
    NONNEGATIVE,
    POSITIVE,
    SWITCH,
    Kernel,
    OutputCopy,
    Param,
    Ref,
    Signal,
    StateCommit,
    StateVar,
    StatusFlag,
    SubsystemModel,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
)
from vdc_compose.kinds.protocol import BuildContext, EntryError, Kind
from vdc_compose.kinds.rigid_link import REFERENCES, Link, joint_transform, joint_units
from vdc_compose.symbolic.spatial import rot_rpy, skew
from vdc_compose.variant.schema import Model, Name, Positive, Vec3


class JointSpaceReference(Model):
    """Every joint follows its own reference ``q_d.<joint>`` (VDC_NOTES section 3)."""

    kind: Literal["joint_space"] = "joint_space"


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
    singularity_floor: Positive = Field(
        1.0e-8, description="smallest det(J W^-1 J^T) used in the inverse [m^6]"
    )
    sway_gain: Positive = Field(
        13.0, description="anti-sway lambda of P-I eq. 30 (lambda_61 = lambda_63 = 13) for passive joints "
        "on the TCP path, on the tool's horizontal offset from the vertical through the first one [1/s]"
    )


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


AXES = ("x", "y", "z")


def build(reference, ctx: BuildContext) -> SubsystemModel:
    """Kernels of the variant's reference law; joints off a TCP path stay joint space (each
    joint's actuator kind may supply its own joint reference: the HSEA's impedance law)."""
    variant, prefix, links = ctx.variant, ctx.prefix, ctx.sog.links_root_to_leaf()
    if isinstance(reference, CartesianTcpReference):
        path = _tcp_path(variant, links)
        model = SubsystemModel(REFERENCES, "cartesian_tcp_reference")
        _add_tcp(model, variant, reference, path, prefix)
        joint_space = [link for link in links if link not in path]
    elif isinstance(reference, CartesianPoseReference):
        path = _pose_path(variant, links)
        model = SubsystemModel(REFERENCES, "cartesian_pose_reference")
        _add_pose(model, variant, reference, path, prefix)
        joint_space = [link for link in links if link not in path]
    else:
        model = SubsystemModel(REFERENCES, "joint_space_reference")
        joint_space = list(links)
    backlash = {a.joint: a.backlash for a in variant.actuators if getattr(a, "backlash", None) is not None}
    own_reference = {a.joint: a for a in variant.actuators if ctx.kind_of(a).joint_reference is not None}
    for link in joint_space:
        if link.joint.passive:
            continue  # no reference: its required velocity is its measured one (rigid_link)
        joint = link.joint.name
        if joint in own_reference:  # e.g. the HSEA load: impedance law of P-VI eq. 37
            actuator = own_reference[joint]
            if ctx.kind_of(actuator).joint_reference(model, link, actuator, ctx):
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
        if joint in backlash:
            _add_backlash(model, joint, backlash[joint], prefix, 1.0 / variant.control.rate_hz)
        else:
            model.kernels.append(_joint_space_kernel(joint, prefix))
    return model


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


def _eta_c(x, width, offset):
    """Smooth step (P-II eq. 52)."""
    return (ca.tanh((x - offset) / width) + 1) / 2


def _eta_s(x, gain):
    """Smooth selector, 1 at x = 0 (P-II eq. 54)."""
    return 1 - ca.tanh(gain * ca.fabs(x))


def backlash_inverse(u_tr, du_tr, theta, width, offset):
    """``v_bc = Y_bc(udot_tr) theta_bc`` and ``Y_bc`` (P-II eq. 55)."""
    y_bc = ca.horzcat(u_tr, _eta_c(du_tr, width, offset), _eta_c(-du_tr, width, offset))
    return y_bc @ theta, y_bc


def _add_backlash(model: SubsystemModel, joint: str, spec, prefix: str, dt: float) -> None:
    """Required velocity through the adaptive backlash inverse (P-II eqs. 55-62)."""
    group = f"backlash_{joint}"
    nominal = (spec.inverse_slope, spec.right_offset, spec.left_offset)
    half = [(u - lo) / 2 for lo, u in zip(spec.lower, spec.upper)]
    model.params += [
        Param(group, nominal, "1, rad, rad", f"backlash inverse [1/m, c_r, c_l] of joint {joint}"),
        Param(f"{group}_adapt", (1.0 if spec.adaptation.enabled else 0.0,), "1", "1 = adapt theta_bc", requires=SWITCH),
        Param(f"{group}_rate_dt", tuple(spec.adaptation.rate * w * w * dt for w in half), "SI",
              "adaptation gain rho_i times the sample time, per element", requires=NONNEGATIVE),
        Param(f"{group}_lower", tuple(spec.lower), "1, rad, rad", "projection lower bounds"),
        Param(f"{group}_upper", tuple(spec.upper), "1, rad, rad", "projection upper bounds"),
        Param(f"{group}_switch", (spec.switch_width, spec.switch_offset, spec.selective_gain, spec.jump_gain),
              "rad/s, rad/s, 1/rad, rad/s", "c_eta_c, x_o, c_eta_s, c_k (P-II eqs. 52, 54, 60)",
              requires=(POSITIVE, NONNEGATIVE, POSITIVE, NONNEGATIVE)),  # c_k = 0: no jump (baseline)
    ]  # fmt: skip
    model.state.append(StateVar(f"{group}_hat", 3, group, f"adapted backlash inverse of joint {joint}"))
    q, dq = ca.SX.sym("q"), ca.SX.sym("dq")
    u_tr, du_tr, ddu_tr = ca.SX.sym("q_d"), ca.SX.sym("dq_d"), ca.SX.sym("ddq_d")
    lam, theta = ca.SX.sym("lambda"), ca.SX.sym("theta", 3)
    switch = ca.SX.sym("switch", 4)
    adapt, rate_dt = ca.SX.sym("adapt"), ca.SX.sym("rate_dt", 3)
    lower, upper = ca.SX.sym("lower", 3), ca.SX.sym("upper", 3)
    width, offset, selective, jump = switch[0], switch[1], switch[2], switch[3]
    v_bc, y_bc = backlash_inverse(u_tr, du_tr, theta, width, offset)
    on_line = v_bc - u_tr * theta[0]
    theta_bv = ca.vertcat(theta[0] * _eta_s(on_line - theta[1], selective),
                          theta[0] * _eta_s(on_line - theta[2], selective),
                          _eta_s(on_line - theta[2], selective), _eta_s(on_line - theta[1], selective))  # eq. 61
    y_bv = ca.horzcat(du_tr * _eta_c(du_tr, width, offset), du_tr * _eta_c(-du_tr, width, offset),
                      jump * _eta_c(du_tr, width, offset), -jump * _eta_c(-du_tr, width, offset))  # eq. 60
    dq_r = y_bv @ theta_bv + lam * (v_bc - q)  # P-II eq. 62
    ddq_r = ca.jtimes(dq_r, ca.vertcat(q, u_tr, du_tr), ca.vertcat(dq, du_tr, ddu_tr))
    s_bc = y_bc.T @ (du_tr - dq)  # P-II eq. 57
    theta_next = ca.if_else(adapt > 0.5, adaptation.clamp(theta + rate_dt * s_bc, lower, upper), theta)
    names = ["q", "dq", "q_d", "dq_d", "ddq_d", "lambda", "theta", "switch", "adapt", "rate_dt", "lower", "upper"]
    function = kernel_function(f"{prefix}_{REFERENCES}_{joint}_backlash",
                               [q, dq, u_tr, du_tr, ddu_tr, lam, theta, switch, adapt, rate_dt, lower, upper],
                               [dq_r, ddq_r, theta_next, v_bc], names,
                               ["dq_r", "ddq_r", "theta_next", "v_bc"])  # fmt: skip
    args = (
        ref_signal("sensor", f"q.{joint}"), ref_signal("sensor", f"dq.{joint}"),
        ref_signal("reference", f"q_d.{joint}"), ref_signal("reference", f"dq_d.{joint}"),
        ref_signal("reference", f"ddq_d.{joint}"), ref_param(REFERENCES, f"lambda_{joint}"),
        Ref("adaptive", REFERENCES, group, 3), ref_param(REFERENCES, f"{group}_switch", 4),
        ref_param(REFERENCES, f"{group}_adapt"), ref_param(REFERENCES, f"{group}_rate_dt", 3),
        ref_param(REFERENCES, f"{group}_lower", 3), ref_param(REFERENCES, f"{group}_upper", 3),
    )  # fmt: skip
    results = (ref_buffer(REFERENCES, f"dq_r_{joint}"), ref_buffer(REFERENCES, f"ddq_r_{joint}"),
               ref_buffer(REFERENCES, f"{group}_next", 3), ref_buffer(REFERENCES, f"{group}_v_bc"))  # fmt: skip
    model.kernels.append(Kernel("reference", function, args, results))
    model.commits.append(StateCommit(Ref("state", REFERENCES, f"{group}_hat", 3),
                                     ref_buffer(REFERENCES, f"{group}_next", 3)))  # fmt: skip
    for i, name in enumerate(("inverse_slope", "right_offset", "left_offset")):
        model.outputs.append(OutputCopy(Signal(f"theta_hat.{group}.{name}", "1" if i == 0 else "rad",
                                               f"adapted backlash {name} of joint {joint}"),
                                        ref_buffer(REFERENCES, f"{group}_next", 3), i))  # fmt: skip


def _carrier_path(variant, links: tuple[Link, ...]) -> list[Link]:
    """Links from the base to the link that carries the TCP (or the tool's parent), root first."""
    reference = variant.reference
    by_name = {link.name: link for link in links}
    tool = variant.tool
    carrier = tool.parent if tool is not None and reference.tcp_link == tool.name else reference.tcp_link
    if carrier not in by_name:
        known = [*by_name, *([tool.name] if tool is not None else [])]
        raise EntryError(("reference", "tcp_link"), f"'{reference.tcp_link}' is not a link or "
                         f"the tool (known: {', '.join(known)})")  # fmt: skip
    path, current = [], by_name[carrier]
    while True:
        path.insert(0, current)
        if current.parent not in by_name:
            break
        current = by_name[current.parent]
    return path


def _tcp_path(variant, links: tuple[Link, ...]) -> list[Link]:
    """Links from the base to the TCP link (or the tool's parent), root first; validated for
    a 3-D task: at least three actuated joints on the path."""
    reference = variant.reference
    path = _carrier_path(variant, links)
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


def tcp_position(path: list[Link], q: ca.SX, rotations: list[ca.SX], translations: list[ca.SX],
                 offset: ca.SX, tail: tuple[ca.SX, ca.SX] | None = None) -> ca.SX:
    """TCP position in the base frame by chaining the joint transforms (URDF convention);
    ``tail`` is a fixed placement (rotation, translation) after the last joint (the tool)."""
    rotation, position = ca.SX.eye(3), ca.SX.zeros(3)
    for i, link in enumerate(path):
        r, p = joint_transform(link, q[i], ca.reshape(rotations[i], 3, 3), translations[i])
        position = position + rotation @ p
        rotation = rotation @ r
    if tail is not None:
        position = position + rotation @ tail[1]
        rotation = rotation @ ca.reshape(tail[0], 3, 3)
    return position + rotation @ offset


def _add_tcp(model: SubsystemModel, variant, reference: CartesianTcpReference,
             path: list[Link], prefix: str) -> None:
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
    a_inv = _adjugate3(a) / ca.fmax(det, floor)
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
    _add_tcp_kernel(model, Kernel("reference", function, args, results), active_joints)
    for i, axis in enumerate(AXES):
        model.outputs.append(OutputCopy(Signal(f"x.tcp.{axis}", "m", f"TCP position (model), {frame} {axis}"),
                                        ref_buffer(REFERENCES, "tcp_position", 3), i))  # fmt: skip


# -- 6-DOF pose of the tool (arm 3 + spherical wrist 3) --------------------------------

RPY = ("roll", "pitch", "yaw")
POSE_JOINTS = 6


def _pose_path(variant, links: tuple[Link, ...]) -> list[Link]:
    """Links from the base to the TCP carrier; exactly six actuated joints, none passive."""
    path = _carrier_path(variant, links)
    joints = [link.joint.name for link in path]
    if any(link.joint.passive for link in path) or len(path) != POSE_JOINTS:
        raise EntryError(("reference", "tcp_link"),
                            f"a 6-DOF pose needs exactly {POSE_JOINTS} actuated joints and no passive one "
                            f"between the base and the TCP, found {len(path)} ({', '.join(joints)})")  # fmt: skip
    if variant.base.kind != "fixed":
        raise EntryError(("base", "kind"), "the 6-DOF pose reference is implemented for a fixed base")
    return path


def tcp_pose(path: list[Link], q: ca.SX, rotations: list[ca.SX], translations: list[ca.SX],
             offset: ca.SX, tail: tuple[ca.SX, ca.SX] | None = None) -> tuple[ca.SX, ca.SX]:
    """TCP rotation and position in the base frame (URDF convention, as ``tcp_position``)."""
    rotation, position = ca.SX.eye(3), ca.SX.zeros(3)
    for i, link in enumerate(path):
        r, p = joint_transform(link, q[i], ca.reshape(rotations[i], 3, 3), translations[i])
        position = position + rotation @ p
        rotation = rotation @ r
    if tail is not None:
        position = position + rotation @ tail[1]
        rotation = rotation @ ca.reshape(tail[0], 3, 3)
    return rotation, position + rotation @ offset


def _vee(m: ca.SX) -> ca.SX:
    """The vector of the skew-symmetric part of a 3x3 matrix."""
    return ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]) / 2


def orientation_error(rotation: ca.SX, desired: ca.SX) -> ca.SX:
    """``e_o = vee(R_d R^T - R R_d^T) / 2 = sin(angle) axis`` of the error rotation R_d R^T
    (base frame); zero when R = R_d, and ``e_o = delta`` to first order for R_d = exp(delta x) R."""
    return _vee(desired @ rotation.T)


def _add_pose(model: SubsystemModel, variant, reference: CartesianPoseReference,
              path: list[Link], prefix: str) -> None:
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
    _add_tcp_kernel(model, Kernel("reference", function, args, results), joints)
    for i, axis in enumerate(AXES):
        model.outputs.append(OutputCopy(Signal(f"x.tcp.{axis}", "m", f"TCP position (model), base {axis}"),
                                        ref_buffer(REFERENCES, "tcp_position", 3), i))  # fmt: skip
        error = Signal(f"e_o.tcp.{axis}", "1", f"orientation error e_o (sin angle x axis), base {axis}")
        model.outputs.append(OutputCopy(error, ref_buffer(REFERENCES, "tcp_orientation_error", 3), i))


def _add_tcp_kernel(model: SubsystemModel, kernel: Kernel, joints: list[str]) -> None:
    """A TCP law's kernel, the scatter of its ``tcp_dq_r``/``tcp_ddq_r`` to the per-joint
    buffers the links read, and its singularity flag (Cartesian and pose laws alike)."""
    n = len(joints)
    model.kernels.append(kernel)
    model.scatters = [
        *[(ref_buffer(REFERENCES, f"dq_r_{j}"), ref_buffer(REFERENCES, "tcp_dq_r", n), i)
          for i, j in enumerate(joints)],
        *[(ref_buffer(REFERENCES, f"ddq_r_{j}"), ref_buffer(REFERENCES, "tcp_ddq_r", n), i)
          for i, j in enumerate(joints)],
    ]  # fmt: skip
    model.flags.append(StatusFlag(ref_buffer(REFERENCES, "tcp_singular"), 0, "denominator"))



def _adjugate3(a: ca.SX) -> ca.SX:
    """Adjugate of a 3x3 matrix (transpose of the cofactor matrix)."""
    c = [[a[(i + 1) % 3, (j + 1) % 3] * a[(i + 2) % 3, (j + 2) % 3]
          - a[(i + 1) % 3, (j + 2) % 3] * a[(i + 2) % 3, (j + 1) % 3] for j in range(3)] for i in range(3)]  # fmt: skip
    return ca.vertcat(*[ca.horzcat(*[c[j][i] for j in range(3)]) for i in range(3)])


def ledger(ctx, model):
    """Not a subsystem of the SOG (no VPF): its sufficient conditions only."""
    from vdc_compose.proof_terms import Ledger

    book = Ledger(model.name, model.kind)  # lambda > 0, bounds: the requirements (prove.py)
    for kernel in model.kernels:
        name = kernel.function.name()
        if name.endswith("_backlash"):
            group = "backlash_" + name[: -len("_backlash")].rsplit(f"{REFERENCES}_", 1)[1]
            aliases = {"theta": group, "lower": f"{group}_lower", "upper": f"{group}_upper",
                       "switch": f"{group}_switch", "lambda": f"lambda_{group[len('backlash_'):]}"}
            book.identities.append(ctx.projection_identity_of(kernel.function, model.name, group, "theta_next",
                                                             "lower", "upper", aliases))  # fmt: skip
    return book


JOINT_SPACE = Kind("joint_space_reference", "reference", "joint-space references q_d.<joint> for every joint "
                   "(VDC_NOTES section 3), with the adaptive backlash inverse where an actuator declares one",
                   build, ledger, schema=JointSpaceReference, tag="joint_space")  # fmt: skip
CARTESIAN_TCP = Kind("cartesian_tcp_reference", "reference", "Cartesian TCP position through the weighted "
                     "pseudo-inverse (P-I eqs. 27-29), anti-sway through passive joints on the path",
                     build, ledger, schema=CartesianTcpReference, tag="cartesian_tcp")  # fmt: skip
POSE_EXAMPLE = """\
# The wrist variant with its gripper commanded as a 6-DOF pose (no shipped variant uses the law).
include: hiab033_wrist.yaml
name: example_pose
reference: {kind: cartesian_pose, tcp_link: gripper, tcp_offset: [0.3, 0.0, 0.0]}
"""
CARTESIAN_POSE = Kind("cartesian_pose_reference", "reference", "6-DOF TCP pose: position and orientation over "
                      "six actuated joints (square inverse)", build, ledger, schema=CartesianPoseReference,
                      tag="cartesian_pose", example=POSE_EXAMPLE)  # fmt: skip
