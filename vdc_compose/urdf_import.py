"""Import a URDF as a variant skeleton: links, joints, inertias and limits; no actuators.

Each movable joint (revolute, continuous, prismatic) becomes a variant link named after
its child link. Fixed joints are lumped as Pinocchio does: the child's inertia is added to
the body it is welded to and its frame is composed into the next joint's origin; mass
welded to the root is carried by the fixed base and dropped. Inertial frames with a
rotation are turned into the link frame (the variant's inertia is about the COM in
link axes). The URDF is read with yourdfpy (the ``urdf`` extra).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vdc_compose import __version__
from vdc_compose.variant.loader import Location, VariantError

MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass
class Body:
    """A rigid body of the skeleton: the URDF links welded together, in its own frame."""

    name: str
    parts: list[tuple[float, np.ndarray, np.ndarray]] = field(default_factory=list)  # mass, COM, inertia at COM
    welded: list[str] = field(default_factory=list)

    def add(self, mass: float, com: np.ndarray, inertia_com: np.ndarray) -> None:
        """Add a rigid body given its mass, COM and inertia about its COM (this body's axes)."""
        self.parts.append((mass, com, inertia_com))

    @property
    def mass(self) -> float:
        return sum(m for m, _, _ in self.parts)

    def com(self) -> np.ndarray:
        if len(self.parts) == 1:
            return self.parts[0][1]
        return sum(m * c for m, c, _ in self.parts) / self.mass

    def inertia_about_com(self) -> np.ndarray:
        """Sum of the parts' inertias moved to the common COM (parallel axis theorem)."""
        if len(self.parts) == 1:
            return self.parts[0][2]
        c = self.com()
        return sum(i + m * ((p - c) @ (p - c) * np.eye(3) - np.outer(p - c, p - c)) for m, p, i in self.parts)


@dataclass
class SkeletonJoint:
    name: str
    kind: str  # revolute or prismatic
    urdf_kind: str
    parent: str
    child: str
    origin: np.ndarray  # 4x4, child joint frame in the parent body frame
    axis: np.ndarray
    lower: float
    upper: float
    effort: float | None
    velocity: float | None


@dataclass
class Skeleton:
    name: str
    source: str
    base: str
    joints: list[SkeletonJoint]
    bodies: dict[str, Body]
    dropped: list[str]  # links welded to the base (their mass is carried by the base)


def rpy_of(rotation: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation matrix."""
    pitch = math.atan2(-rotation[2, 0], math.hypot(rotation[0, 0], rotation[1, 0]))
    if math.isclose(abs(pitch), math.pi / 2, abs_tol=1e-12):  # gimbal lock: put it all in yaw
        return 0.0, pitch, math.atan2(-rotation[0, 1], rotation[1, 1])
    return math.atan2(rotation[2, 1], rotation[2, 2]), pitch, math.atan2(rotation[1, 0], rotation[0, 0])


def _line_of(text: str, tag: str, name: str) -> int:
    match = re.search(rf"<{tag}\b[^>]*\bname\s*=\s*[\"']{re.escape(name)}[\"']", text)
    return text.count("\n", 0, match.start()) + 1 if match else 1


def read_urdf(path: Path) -> Skeleton:
    """The skeleton of a URDF file; a URDF the variant format cannot hold is a VariantError."""
    import yourdfpy

    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        robot = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                   build_collision_scene_graph=False, load_collision_meshes=False).robot  # fmt: skip
    except Exception as exc:  # yourdfpy raises bare exceptions of several kinds on bad XML
        raise VariantError(Location(path, 1), "", f"cannot read the URDF: {exc}") from None

    def error(tag: str, name: str, message: str) -> VariantError:
        return VariantError(Location(path, _line_of(text, tag, name)), f"{tag} {name}", message)

    children = {j.child for j in robot.joints}
    roots = [link.name for link in robot.links if link.name not in children]
    if len(roots) != 1:
        raise VariantError(Location(path, 1), "", f"expected one root link, found {len(roots)}: {', '.join(roots)}")
    links = {link.name: link for link in robot.links}
    by_parent: dict[str, list] = {}
    for joint in robot.joints:
        by_parent.setdefault(joint.parent, []).append(joint)

    base = roots[0]
    bodies: dict[str, Body] = {}
    joints: list[SkeletonJoint] = []
    dropped: list[str] = []
    # (URDF link, the body it is welded to, the link frame in that body's frame)
    pending = [(base, base, np.eye(4))]
    while pending:
        link_name, owner, frame = pending.pop(0)
        inertial = links[link_name].inertial
        if inertial is not None and inertial.mass:
            if owner == base:
                dropped.append(link_name)
            else:
                placement = frame @ (inertial.origin if inertial.origin is not None else np.eye(4))
                rotation = placement[:3, :3]
                bodies[owner].add(float(inertial.mass), placement[:3, 3], rotation @ inertial.inertia @ rotation.T)
                if link_name != owner:
                    bodies[owner].welded.append(link_name)
        for joint in by_parent.get(link_name, []):
            origin = frame @ (joint.origin if joint.origin is not None else np.eye(4))
            if joint.type == "fixed":
                pending.append((joint.child, owner, origin))
                continue
            if joint.type not in MOVABLE:
                raise error("joint", joint.name, f"a {joint.type} joint has no variant equivalent; "
                                                 "use revolute, continuous, prismatic or fixed")  # fmt: skip
            axis = np.array(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
            if np.linalg.norm(axis) == 0:
                raise error("joint", joint.name, "the axis is zero")
            limit = joint.limit
            if joint.type == "continuous":
                lower, upper = -2 * math.pi, 2 * math.pi  # the variant needs bounds: two turns
            elif limit is None or limit.lower is None or limit.upper is None or not limit.lower < limit.upper:
                raise error("joint", joint.name, "needs <limit lower=... upper=...> with lower < upper")
            else:
                lower, upper = float(limit.lower), float(limit.upper)
            effort = float(limit.effort) if limit is not None and limit.effort else None
            velocity = float(limit.velocity) if limit is not None and limit.velocity else None
            kind = "prismatic" if joint.type == "prismatic" else "revolute"
            joints.append(SkeletonJoint(joint.name, kind, joint.type, owner, joint.child, origin,
                                        axis / np.linalg.norm(axis), lower, upper, effort, velocity))  # fmt: skip
            bodies[joint.child] = Body(joint.child)
            pending.append((joint.child, joint.child, np.eye(4)))
    if not joints:
        raise VariantError(Location(path, 1), "", "the URDF has no revolute, continuous or prismatic joint")
    for name, body in bodies.items():
        if body.mass <= 0:
            raise error("link", name, "has no mass: a variant link needs a positive mass and inertia")
    return Skeleton(robot.name, path.name, base, joints, bodies, dropped)


def _num(value: float) -> str:
    value = float(value)
    return "0.0" if value == 0 else repr(value)  # no -0.0 in the YAML


def _vec(values) -> str:
    return "[" + ", ".join(_num(v) for v in values) + "]"


def _yaml_name(name: str) -> str:
    return name if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) else '"' + name.replace('"', '\\"') + '"'


def skeleton_yaml(skeleton: Skeleton) -> str:
    """The variant skeleton as YAML text; actuators left for the user, listed in comments."""
    lines = [
        f"# Variant skeleton imported from {skeleton.source} by `vdc-compose from-urdf` (vdc-compose {__version__}).",
        "# Links, joints, inertias and limits are the URDF's; fixed joints are lumped into the body",
        "# they weld to (as Pinocchio does). Before composing, add what a URDF does not say:",
        "#   actuators: one per joint (or `passive: true` on the joint), e.g.",
        "#     - include: vdc:modules/actuators/hiab033_lift_cylinder.yaml",
        "#       name: <actuator>",
        "#       joint: <joint>",
        "#   the joints to drive:",
    ]
    for joint in skeleton.joints:
        effort = f", effort limit {_num(joint.effort)}" if joint.effort else ""
        lines.append(f"#     {joint.name} ({joint.urdf_kind}{effort})")
    lines.append("#   hydraulics (supply_pressure, tank_pressure) and control gains where the defaults do not fit.")
    if skeleton.dropped:
        lines.append(f"# Welded to the fixed base, their mass is not in the model: {', '.join(skeleton.dropped)}.")
    lines += [f"name: {_yaml_name(skeleton.name)}", f"description: skeleton of {skeleton.source}",
              f"base: {{kind: fixed, name: {_yaml_name(skeleton.base)}, gravity: [0.0, 0.0, -9.81]}}",
              "links:"]  # fmt: skip
    for joint in skeleton.joints:
        body = skeleton.bodies[joint.child]
        inertia = body.inertia_about_com()
        inertia = (inertia + inertia.T) / 2
        limits = [f"lower: {_num(joint.lower)}", f"upper: {_num(joint.upper)}"]
        limits += [f"velocity: {_num(joint.velocity)}"] if joint.velocity else []
        limits += [f"effort: {_num(joint.effort)}"] if joint.effort else []
        lines += [
            f"  - name: {_yaml_name(body.name)}",
            f"    parent: {_yaml_name(joint.parent)}",
            "    joint:",
            f"      name: {_yaml_name(joint.name)}",
            f"      type: {joint.kind}",
            f"      axis: {_vec(joint.axis)}",
            f"      origin: {{xyz: {_vec(joint.origin[:3, 3])}, rpy: {_vec(rpy_of(joint.origin[:3, :3]))}}}",
            f"      limits: {{{', '.join(limits)}}}",
            "    inertial:",
            f"      mass: {_num(body.mass)}",
            f"      com: {_vec(body.com())}",
            f"      inertia: [{', '.join(_vec(row) for row in inertia)}]",
        ]
        if body.welded:
            lines.insert(len(lines) - 3, f"    # lumped here: {', '.join(body.welded)}")
    return "\n".join(lines) + "\n"
