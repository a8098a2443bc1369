"""Export a variant's rigid-body model as URDF (names = YAML names), for Pinocchio.

Links carry their inertials (COM origin, inertia about the COM), joints their origin,
axis and limits. Actuators are massless in the controller model and are not exported.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from vdc_compose.variant.format import Variant


def _vec(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def to_urdf(variant: Variant) -> str:
    lines = ['<?xml version="1.0"?>', f"<robot name={quoteattr(variant.name)}>"]
    lines.append(f"  <link name={quoteattr(variant.base.name)}/>")
    for link in variant.links:
        i = link.inertial.inertia
        lines += [
            f"  <link name={quoteattr(link.name)}>",
            "    <inertial>",
            f'      <origin xyz="{_vec(link.inertial.com)}" rpy="0 0 0"/>',
            f'      <mass value="{float(link.inertial.mass)!r}"/>',
            f'      <inertia ixx="{i[0][0]!r}" ixy="{i[0][1]!r}" ixz="{i[0][2]!r}" '
            f'iyy="{i[1][1]!r}" iyz="{i[1][2]!r}" izz="{i[2][2]!r}"/>',
            "    </inertial>",
            "  </link>",
        ]
    for link in variant.links:
        j = link.joint
        kind = "revolute" if j.type == "revolute" else "prismatic"
        lim = j.limits
        lines += [
            f"  <joint name={quoteattr(j.name)} type={quoteattr(kind)}>",
            f"    <parent link={quoteattr(link.parent)}/>",
            f"    <child link={quoteattr(link.name)}/>",
            f'    <origin xyz="{_vec(j.origin.xyz)}" rpy="{_vec(j.origin.rpy)}"/>',
            f'    <axis xyz="{_vec(j.axis)}"/>',
            f'    <limit lower="{lim.lower!r}" upper="{lim.upper!r}" effort="{lim.effort!r}" '
            f'velocity="{lim.velocity!r}"/>',
            "  </joint>",
        ]
    if variant.tool is not None:
        tool = variant.tool
        mass, com, i = tool.total_inertial()  # tool + payload as one rigid body
        lines += [
            f"  <link name={quoteattr(tool.name)}>",
            "    <inertial>",
            f'      <origin xyz="{_vec(com)}" rpy="0 0 0"/>',
            f'      <mass value="{float(mass)!r}"/>',
            f'      <inertia ixx="{i[0][0]!r}" ixy="{i[0][1]!r}" ixz="{i[0][2]!r}" '
            f'iyy="{i[1][1]!r}" iyz="{i[1][2]!r}" izz="{i[2][2]!r}"/>',
            "    </inertial>",
            "  </link>",
            f"  <joint name={quoteattr(tool.name + '_mount')} type=\"fixed\">",
            f"    <parent link={quoteattr(tool.parent)}/>",
            f"    <child link={quoteattr(tool.name)}/>",
            f'    <origin xyz="{_vec(tool.origin.xyz)}" rpy="{_vec(tool.origin.rpy)}"/>',
            "  </joint>",
        ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
