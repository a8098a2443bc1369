"""Every subsystem kind, one line each (Pinocchio's joint collection, Crocoddyl's residual list).

The order is the order of the schema unions (``kind:`` tags) and of the certificate's
assumptions. Adding a kind: its module under ``kinds/`` ending in ``KIND = Kind(...)`` and one line
here (docs/adding-a-kind.md).
"""

from __future__ import annotations

from vdc_compose.kinds import (
    fixed_base,
    floating_base,
    helical_rotary,
    hsea_linear,
    hydraulic_motor,
    linear_cylinder,
    rack_and_pinion,
    rigid_link,
    series_elastic,
    tool_object,
    triangle_cylinder,
)
from vdc_compose.kinds.protocol import Kind
from vdc_compose.kinds.references import cartesian_pose, cartesian_tcp, joint_space

KINDS: tuple[Kind, ...] = (
    fixed_base.KIND,
    floating_base.KIND,
    rigid_link.KIND,
    tool_object.KIND,
    triangle_cylinder.KIND,
    rack_and_pinion.KIND,
    linear_cylinder.KIND,
    helical_rotary.KIND,
    series_elastic.KIND,
    hydraulic_motor.KIND,
    series_elastic.ENVIRONMENT_KIND,
    joint_space.KIND,
    cartesian_tcp.KIND,
    cartesian_pose.KIND,
    hsea_linear.KIND,
)

BY_NAME: dict[str, Kind] = {kind.name: kind for kind in KINDS}


def kind_named(name: str) -> Kind:
    """The kind registered as ``name``."""
    return BY_NAME[name]


def kind_of(entry) -> Kind:
    """The kind of a YAML entry (a schema object): by its ``kind:`` tag where its schema is one
    member of a union, else by its schema type."""
    tag = getattr(entry, "kind", None)
    for kind in KINDS:
        if kind.schema is not None and isinstance(entry, kind.schema) and (kind.tag is None or kind.tag == tag):
            return kind
    raise LookupError(f"no registered kind for {type(entry).__name__}")


def kind_of_node(node) -> Kind:
    """The kind of an SOG node: the one it names, else the kind of the entry it is built from."""
    return BY_NAME[node.part] if getattr(node, "part", "") else kind_of(node.model)


def controller_kind(tag: str) -> Kind:
    """The controller kind a variant's ``controller:`` names (other than the VDC plan)."""
    return next(kind for kind in KINDS if kind.role == "controller" and kind.tag == tag)


def in_role(role: str) -> tuple[Kind, ...]:
    return tuple(kind for kind in KINDS if kind.role == role)


def schemas_in_role(role: str) -> tuple[type, ...]:
    """The schema models of the kinds of ``role``, in registry order (the variant format's unions)."""
    return tuple(kind.schema for kind in in_role(role) if kind.schema is not None)


def controller_tags() -> tuple[str, ...]:
    """The ``controller:`` values other than ``vdc`` (controller kinds)."""
    return tuple(kind.tag for kind in in_role("controller"))
