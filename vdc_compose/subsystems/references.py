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
    OutputCopy,
    Param,
    Signal,
    StatusFlag,
    SubsystemModel,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
)
from vdc_compose.subsystems.rigid_link import REFERENCES, joint_transform, joint_units
from vdc_compose.variant.loader import variant_error
from vdc_compose.variant.schema import CartesianTcpReference, Link, Variant

AXES = ("x", "y", "z")


def build(variant: Variant, links: tuple[Link, ...], prefix: str) -> SubsystemModel:
    """Kernels of the variant's reference law; joints off a TCP path stay joint space."""
    reference = variant.reference
    if isinstance(reference, CartesianTcpReference):
        path = _tcp_path(variant, links)
        model = SubsystemModel(REFERENCES, "cartesian_tcp_reference")
        _add_tcp(model, variant, reference, path, prefix)
        joint_space = [link for link in links if link not in path]
    else:
        model = SubsystemModel(REFERENCES, "joint_space_reference")
        joint_space = list(links)
    for link in joint_space:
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


def _tcp_path(variant: Variant, links: tuple[Link, ...]) -> list[Link]:
    """Links from the base to the TCP link, root first; validated for a 3-D task."""
    reference = variant.reference
    by_name = {link.name: link for link in links}
    if reference.tcp_link not in by_name:
        raise variant_error(variant, ("reference", "tcp_link"),
                            f"'{reference.tcp_link}' is not a link (links: {', '.join(by_name)})")  # fmt: skip
    path, current = [], by_name[reference.tcp_link]
    while True:
        path.insert(0, current)
        if current.parent not in by_name:
            break
        current = by_name[current.parent]
    joints = [link.joint.name for link in path]
    for joint in reference.weights:
        if joint not in joints:
            raise variant_error(variant, ("reference", "weights", joint),
                                f"'{joint}' is not a joint between the base and the TCP "
                                f"({', '.join(joints)})")  # fmt: skip
    if any(link.joint.passive for link in path):
        raise variant_error(variant, ("reference", "tcp_link"), "the TCP path contains a passive joint")
    if len(path) < 3:
        raise variant_error(variant, ("reference", "tcp_link"),
                            f"a 3-D TCP position needs at least 3 joints on its path, found {len(path)}")  # fmt: skip
    return path


def tcp_position(path: list[Link], q: ca.SX, rotations: list[ca.SX], translations: list[ca.SX],
                 offset: ca.SX) -> ca.SX:
    """TCP position in the base frame by chaining the joint transforms (URDF convention)."""
    rotation, position = ca.SX.eye(3), ca.SX.zeros(3)
    for i, link in enumerate(path):
        r, p = joint_transform(link, q[i], ca.reshape(rotations[i], 3, 3), translations[i])
        position = position + rotation @ p
        rotation = rotation @ r
    return position + rotation @ offset


def _add_tcp(model: SubsystemModel, variant: Variant, reference: CartesianTcpReference,
             path: list[Link], prefix: str) -> None:
    n = len(path)
    joints = [link.joint.name for link in path]
    for axis in AXES:
        model.references += [
            Signal(f"x_d.tcp.{axis}", "m", f"desired TCP position, base {axis}"),
            Signal(f"dx_d.tcp.{axis}", "m/s", f"desired TCP velocity, base {axis}"),
            Signal(f"ddx_d.tcp.{axis}", "m/s^2", f"desired TCP acceleration, base {axis}"),
        ]
    model.params += [
        Param("tcp_gain", (reference.gain,), "1/s", "Lambda of xdot_r = xdot_d + Lambda (x_d - x)"),
        Param("tcp_weights", tuple(float(reference.weights.get(j, 1.0)) for j in joints), "1",
              f"diagonal of W over joints {', '.join(joints)}"),
        Param("tcp_offset", tuple(reference.tcp_offset), "m", f"TCP in the frame of {reference.tcp_link}"),
        Param("tcp_singularity_floor", (reference.singularity_floor,), "m^6",
              "smallest det(J W^-1 J^T) used in the inverse"),
    ]  # fmt: skip
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    x_d, dx_d, ddx_d = ca.SX.sym("x_d", 3), ca.SX.sym("dx_d", 3), ca.SX.sym("ddx_d", 3)
    rotations = [ca.SX.sym(f"origin_rotation_{j}", 9) for j in joints]
    translations = [ca.SX.sym(f"origin_translation_{j}", 3) for j in joints]
    gain, weights = ca.SX.sym("tcp_gain"), ca.SX.sym("tcp_weights", n)
    offset, floor = ca.SX.sym("tcp_offset", 3), ca.SX.sym("tcp_singularity_floor")
    x = tcp_position(path, q, rotations, translations, offset)
    jac = ca.jacobian(x, q)
    w_inv = ca.diag(1 / weights)
    a = jac @ w_inv @ jac.T
    det = ca.det(a)
    singular = det < floor
    a_inv = _adjugate3(a) / ca.fmax(det, floor)
    dx_r = dx_d + gain * (x_d - x)  # P-I: Cartesian required velocity
    dq_r = w_inv @ jac.T @ a_inv @ dx_r  # P-I eqs. 28-29
    # Analytic derivative along the measured joint velocities and the reference motion.
    ddq_r = ca.jtimes(dq_r, ca.vertcat(q, x_d, dx_d), ca.vertcat(dq, dx_d, ddx_d))
    inputs = [("q", q), ("dq", dq), ("x_d", x_d), ("dx_d", dx_d), ("ddx_d", ddx_d),
              *[(f"origin_rotation_{j}", r) for j, r in zip(joints, rotations)],
              *[(f"origin_translation_{j}", t) for j, t in zip(joints, translations)],
              ("tcp_gain", gain), ("tcp_weights", weights), ("tcp_offset", offset),
              ("tcp_singularity_floor", floor)]  # fmt: skip
    outputs = [("dq_r", dq_r), ("ddq_r", ddq_r), ("tcp_position", x), ("singular", singular)]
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
        ref_param(REFERENCES, "tcp_gain"), ref_param(REFERENCES, "tcp_weights", n),
        ref_param(REFERENCES, "tcp_offset", 3), ref_param(REFERENCES, "tcp_singularity_floor"),
    )  # fmt: skip
    results = (ref_buffer(REFERENCES, "tcp_dq_r", n), ref_buffer(REFERENCES, "tcp_ddq_r", n),
               ref_buffer(REFERENCES, "tcp_position", 3), ref_buffer(REFERENCES, "tcp_singular"))  # fmt: skip
    model.kernels.append(Kernel("reference", function, args, results))
    model.scatters = [
        *[(ref_buffer(REFERENCES, f"dq_r_{j}"), ref_buffer(REFERENCES, "tcp_dq_r", n), i)
          for i, j in enumerate(joints)],
        *[(ref_buffer(REFERENCES, f"ddq_r_{j}"), ref_buffer(REFERENCES, "tcp_ddq_r", n), i)
          for i, j in enumerate(joints)],
    ]  # fmt: skip
    model.flags.append(StatusFlag(ref_buffer(REFERENCES, "tcp_singular"), 0, "denominator"))
    for i, axis in enumerate(AXES):
        model.outputs.append(OutputCopy(Signal(f"x.tcp.{axis}", "m", f"TCP position (model), base {axis}"),
                                        ref_buffer(REFERENCES, "tcp_position", 3), i))  # fmt: skip


def _adjugate3(a: ca.SX) -> ca.SX:
    """Adjugate of a 3x3 matrix (transpose of the cofactor matrix)."""
    c = [[a[(i + 1) % 3, (j + 1) % 3] * a[(i + 2) % 3, (j + 2) % 3]
          - a[(i + 1) % 3, (j + 2) % 3] * a[(i + 2) % 3, (j + 1) % 3] for j in range(3)] for i in range(3)]  # fmt: skip
    return ca.vertcat(*[ca.horzcat(*[c[j][i] for j in range(3)]) for i in range(3)])


def ledger(ctx, model):
    """Not a subsystem of the SOG (no VPF): its sufficient conditions only."""
    from vdc_compose.proof_terms import Ledger, condition_positive

    book = Ledger(model.name, model.kind)
    for p in model.params:
        if p.name.startswith("lambda_"):
            book.conditions.append(condition_positive(f"{model.name}: {p.name} > 0", p.default, p.name))
    return book
