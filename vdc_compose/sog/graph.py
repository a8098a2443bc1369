"""Decompose a Variant into its SOG and validate it as a directed tree rooted at the base.

Nodes are subsystems (the base, one rigid body per link, one actuator per actuated
joint); edges are cuts: a virtual cutting point (VCP) between a parent body and a child
body at the child's joint frame, or an actuator power port at a joint. Every cut has
exactly one driving and one driven side (VDC_NOTES section 4).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from vdc_compose.kinds.protocol import EntryError
from vdc_compose.kinds.registry import controller_kind, kind_named, kind_of
from vdc_compose.variant.format import Link, Variant
from vdc_compose.variant.loader import format_path, variant_error
from vdc_compose.variant.plausible import range_for, slip_hint
from vdc_compose.variant.schema import Hydraulics


@dataclass(frozen=True)
class Node:
    name: str
    kind: str  # the kind's node label (picture, manifest): its name, or its role for actuators
    model: object  # the schema object the subsystem is built from
    part: str = ""  # the registered kind (kinds/registry.py); "" = the kind of ``model``


@dataclass(frozen=True)
class Cut:
    """A directed edge: power flows are counted + at ``driven`` and - at ``driving``."""

    name: str
    kind: Literal["vcp", "port"]
    driving: str
    driven: str
    frame: str  # the frame the VPF is expressed in, e.g. "B_lift"
    joint: str


@dataclass(frozen=True)
class SOG:
    variant: Variant
    nodes: tuple[Node, ...]
    cuts: tuple[Cut, ...]
    root: str

    def node(self, name: str) -> Node:
        return next(n for n in self.nodes if n.name == name)

    def links_root_to_leaf(self) -> tuple[Link, ...]:
        """Links in an order where every parent comes before its children."""
        order: list[Link] = []
        frontier = [self.root]
        while frontier:
            parent = frontier.pop(0)
            for cut in self.cuts:
                if cut.kind == "vcp" and cut.driving == parent and isinstance(self.node(cut.driven).model, Link):
                    order.append(self.node(cut.driven).model)
                    frontier.append(cut.driven)
        return tuple(order)

    def actuator_of(self, joint: str):
        for node in self.nodes:
            if node.kind == "actuator" and node.model.joint == joint:  # the role label, not a kind
                return node.model
        return None

    def link_of_joint(self, joint: str) -> Link:
        return next(link for link in self.variant.links if link.joint.name == joint)


# The certificate checks each valve inverse over tank + margin < p_a, p_b < supply - margin
# (the prover), so the supply must exceed the tank by two margins.
PRESSURE_MARGIN = 1.0e6  # Pa
# (The valve-capacity check of every actuator is its kind's: kinds/cylinder_actuator.py.)


def build_sog(variant: Variant) -> SOG:
    """Build and validate the SOG; raise VariantError naming the offending field."""
    _check_unique_names(variant)
    _check_pressures(variant)
    links = {link.name: link for link in variant.links}
    base = variant.base.name
    for i, link in enumerate(variant.links):
        if link.parent != base and link.parent not in links:
            known = ", ".join([base, *links])
            raise variant_error(
                variant, ("links", i, "parent"),
                f"'{link.parent}' is neither the base nor a link (known: {known}); "
                "every link must hang from an existing frame",
            )  # fmt: skip
    _check_tree(variant, links, base)

    base_kind = kind_of(variant.base)
    nodes = [Node(base, base_kind.node_label, variant.base, base_kind.name)]
    cuts: list[Cut] = []
    for link in variant.links:
        link_kind = kind_of(link)
        nodes.append(Node(link.name, link_kind.node_label, link, link_kind.name))
        cuts.append(
            Cut(f"vcp_{link.joint.name}", "vcp", link.parent, link.name, f"B_{link.joint.name}",
                link.joint.name)
        )  # fmt: skip
    joints = {link.joint.name: (i, link) for i, link in enumerate(variant.links)}
    driven_by: dict[str, str] = {}
    for k, actuator in enumerate(variant.actuators):
        if actuator.joint not in joints:
            raise variant_error(
                variant, ("actuators", k, "joint"),
                f"'{actuator.joint}' is not a joint of this variant "
                f"(joints: {', '.join(joints)})",
            )  # fmt: skip
        i, link = joints[actuator.joint]
        if link.joint.passive:
            raise variant_error(
                variant, ("actuators", k, "joint"),
                f"joint '{actuator.joint}' is declared passive and cannot have an actuator",
            )  # fmt: skip
        if actuator.joint in driven_by:
            raise variant_error(
                variant, ("actuators", k, "joint"),
                f"joint '{actuator.joint}' is already driven by '{driven_by[actuator.joint]}'; "
                "a joint has exactly one actuator (a cut with two drivers)",
            )  # fmt: skip
        driven_by[actuator.joint] = actuator.name
        actuator_kind = kind_of(actuator)
        if actuator_kind.check is not None:
            located(variant, actuator_kind.check, variant, k, actuator, link)
        nodes.append(Node(actuator.name, actuator_kind.node_label, actuator, actuator_kind.name))
        cuts.append(
            Cut(f"port_{actuator.joint}", "port", actuator.name, link.name,
                f"joint_{actuator.joint}", actuator.joint)
        )  # fmt: skip
    if variant.tool is not None:
        tool = variant.tool
        if tool.parent not in links:
            raise variant_error(variant, ("tool", "parent"),
                                f"'{tool.parent}' is not a link (links: {', '.join(links)}); "
                                "the tool hangs from a link")  # fmt: skip
        tool_kind = kind_of(tool)
        nodes.append(Node(tool.name, tool_kind.node_label, tool, tool_kind.name))
        cuts.append(Cut(f"vcp_{tool.name}", "vcp", tool.parent, tool.name, f"T_{tool.name}", ""))
    for actuator in variant.actuators:  # nodes a kind adds beside its own (an environment cut)
        extra = kind_of(actuator).extra_nodes
        for added in extra(actuator, joints[actuator.joint][1]) if extra is not None else ():
            nodes.append(Node(added.name, kind_named(added.kind).node_label, actuator, added.kind))
            cuts.append(Cut(added.cut, "vcp", added.driving, added.name, added.frame, ""))
    if variant.controller != "vdc":
        check = controller_kind(variant.controller).check_variant
        if check is not None:
            located(variant, check, variant)
    for name, (i, link) in joints.items():
        if not link.joint.passive and name not in driven_by:
            raise variant_error(
                variant, ("links", i, "joint"),
                f"joint '{name}' has no actuator; add one under 'actuators' or set passive: true",
            )  # fmt: skip
    return SOG(variant, tuple(nodes), tuple(cuts), base)


def located(variant: Variant, call, *args):
    """``call(*args)``, with a kind's EntryError turned into a VariantError naming file and line."""
    try:
        return call(*args)
    except EntryError as exc:
        raise variant_error(variant, exc.path, exc.message) from None


def _check_unique_names(variant: Variant) -> None:
    seen: dict[str, tuple] = {variant.base.name: ("base", "name")}
    entries = [(("links", i, "name"), link.name) for i, link in enumerate(variant.links)]
    entries += [(("links", i, "joint", "name"), l.joint.name) for i, l in enumerate(variant.links)]
    entries += [(("actuators", k, "name"), a.name) for k, a in enumerate(variant.actuators)]
    if variant.tool is not None:
        entries.append((("tool", "name"), variant.tool.name))
    joint_names: set[str] = set()
    for path, name in entries:
        is_joint = "joint" in path
        if is_joint:
            if name in joint_names:
                raise variant_error(variant, path, f"joint name '{name}' is used twice")
            joint_names.add(name)
            continue
        if name in seen:
            raise variant_error(
                variant, path, f"name '{name}' is already used at {format_path(seen[name])}; "
                "subsystem names must be unique",
            )  # fmt: skip
        seen[name] = path


def _check_tree(variant: Variant, links: dict[str, Link], base: str) -> None:
    """Every link must reach the base through its parents: no loop, nothing dangling."""
    index = {link.name: i for i, link in enumerate(variant.links)}
    for link in variant.links:
        seen = [link.name]
        current = link
        while current.parent != base:
            if current.parent in seen:
                cycle = " -> ".join([*seen[seen.index(current.parent):], current.parent])
                raise variant_error(
                    variant, ("links", index[current.name], "parent"),
                    f"the links form a loop ({cycle}); the SOG must be a tree rooted at "
                    f"'{base}' (cut closed chains first)",
                )  # fmt: skip
            seen.append(current.parent)
            current = links[current.parent]


def _check_pressures(variant: Variant) -> None:
    """Supply over tank by more than the two margins the certificate samples within."""
    hyd = variant.hydraulics
    window = hyd.supply_pressure - hyd.tank_pressure
    if window <= 2 * PRESSURE_MARGIN:
        hint = slip_hint(range_for(Hydraulics, "supply_pressure"), hyd.supply_pressure)
        raise variant_error(
            variant, ("hydraulics", "supply_pressure"),
            f"supply_pressure ({hyd.supply_pressure:g} Pa) exceeds tank_pressure ({hyd.tank_pressure:g} Pa) by "
            f"{window:g} Pa; expected more than {2 * PRESSURE_MARGIN:g} Pa (the valve inverse is certified for "
            f"chamber pressures {PRESSURE_MARGIN:g} Pa inside both){hint}",
        )  # fmt: skip
