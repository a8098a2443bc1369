"""The geometry the TCP laws share: the carrier's path, the TCP pose, the scatter of ``qdot_r``."""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca

from vdc_compose.kinds.model import (
    Kernel,
    ModelBuilder,
    StatusFlag,
    SubsystemModel,
    ref_buffer,
)
from vdc_compose.kinds.protocol import BuildContext, EntryError
from vdc_compose.kinds.references.joint_space import add_joint_references
from vdc_compose.kinds.rigid_link import REFERENCES, Link, joint_transform

AXES = ("x", "y", "z")


def carrier_path(variant, links: tuple[Link, ...]) -> list[Link]:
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


def tcp_pose(
    path: list[Link],
    q: ca.SX,
    rotations: list[ca.SX],
    translations: list[ca.SX],
    offset: ca.SX,
    tail: tuple[ca.SX, ca.SX] | None = None,
) -> tuple[ca.SX, ca.SX]:
    """TCP rotation and position in the base frame by chaining the joint transforms (URDF
    convention); ``tail`` is a fixed placement (rotation, translation) after the last joint (the tool)."""
    rotation, position = ca.SX.eye(3), ca.SX.zeros(3)
    for i, link in enumerate(path):
        r, p = joint_transform(link, q[i], ca.reshape(rotations[i], 3, 3), translations[i])
        position = position + rotation @ p
        rotation = rotation @ r
    if tail is not None:
        position = position + rotation @ tail[1]
        rotation = rotation @ ca.reshape(tail[0], 3, 3)
    return rotation, position + rotation @ offset


def tcp_position(
    path: list[Link],
    q: ca.SX,
    rotations: list[ca.SX],
    translations: list[ca.SX],
    offset: ca.SX,
    tail: tuple[ca.SX, ca.SX] | None = None,
) -> ca.SX:
    """TCP position in the base frame by chaining the joint transforms (URDF convention);
    ``tail`` is a fixed placement (rotation, translation) after the last joint (the tool)."""
    return tcp_pose(path, q, rotations, translations, offset, tail)[1]


def add_tcp_kernel(model: ModelBuilder, kernel: Kernel, joints: list[str]) -> None:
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


def adjugate3(a: ca.SX) -> ca.SX:
    """Adjugate of a 3x3 matrix (transpose of the cofactor matrix)."""
    c = [[a[(i + 1) % 3, (j + 1) % 3] * a[(i + 2) % 3, (j + 2) % 3]
          - a[(i + 1) % 3, (j + 2) % 3] * a[(i + 2) % 3, (j + 1) % 3] for j in range(3)] for i in range(3)]  # fmt: skip
    return ca.vertcat(*[ca.horzcat(*[c[j][i] for j in range(3)]) for i in range(3)])


def build_on_path(reference, ctx: BuildContext, kind: str, path_of: Callable, add_law: Callable) -> SubsystemModel:
    """A TCP law's model: ``add_law`` on the joints of the path ``path_of`` finds, joint space off it."""
    variant, links = ctx.variant, ctx.sog.links_root_to_leaf()
    path = path_of(variant, links)
    model = ModelBuilder(REFERENCES, kind)
    add_law(model, variant, reference, path, ctx.prefix)
    add_joint_references(model, [link for link in links if link not in path], ctx)
    return model.freeze()
