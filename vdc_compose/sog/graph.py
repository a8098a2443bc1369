"""Decompose a Variant into its SOG and validate it as a directed tree rooted at the base.

Nodes are subsystems (the base, one rigid body per link, one actuator per actuated
joint); edges are cuts: a virtual cutting point (VCP) between a parent body and a child
body at the child's joint frame, or an actuator power port at a joint. Every cut has
exactly one driving and one driven side (VDC_NOTES section 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from vdc_compose.variant.loader import format_path, variant_error
from vdc_compose.variant.plausible import range_for, slip_hint
from vdc_compose.variant.schema import (
    HelicalRotaryActuator,
    LinearCylinderActuator,
    Link,
    RackAndPinionActuator,
    SeriesElasticActuator,
    TriangleCylinderActuator,
    Variant,
)

NodeKind = Literal["fixed_base", "floating_base", "rigid_link", "tool_object", "actuator", "environment"]


@dataclass(frozen=True)
class Node:
    name: str
    kind: NodeKind
    model: object  # the schema object the subsystem is built from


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
                if cut.kind == "vcp" and cut.driving == parent and self.node(cut.driven).kind == "rigid_link":
                    order.append(self.node(cut.driven).model)
                    frontier.append(cut.driven)
        return tuple(order)

    def actuator_of(self, joint: str):
        for node in self.nodes:
            if node.kind == "actuator" and node.model.joint == joint:
                return node.model
        return None

    def link_of_joint(self, joint: str) -> Link:
        return next(link for link in self.variant.links if link.joint.name == joint)


# The certificate checks each valve inverse over tank + margin < p_a, p_b < supply - margin
# (prove.py), so the supply must exceed the tank by two margins.
PRESSURE_MARGIN = 1.0e6  # Pa
# Below this fraction of the joint's velocity limit, a valve at full opening cannot move the
# cylinder in any useful way (a unit slip in bore, flow or pressure; shipped variants: 0.8-2.8).
MIN_VALVE_SPEED_FRACTION = 0.01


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

    nodes = [Node(base, f"{variant.base.kind}_base", variant.base)]
    cuts: list[Cut] = []
    for link in variant.links:
        nodes.append(Node(link.name, "rigid_link", link))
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
        _check_transmission(variant, k, actuator, link)
        _check_valve_capacity(variant, k, actuator, link)
        nodes.append(Node(actuator.name, "actuator", actuator))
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
        nodes.append(Node(tool.name, "tool_object", tool))
        cuts.append(Cut(f"vcp_{tool.name}", "vcp", tool.parent, tool.name, f"T_{tool.name}", ""))
    for actuator in variant.actuators:
        if isinstance(actuator, SeriesElasticActuator):  # the load's environment cut {G} (P-VI eq. 12)
            load = joints[actuator.joint][1]
            name = environment_name(load.name)
            nodes.append(Node(name, "environment", actuator))
            cuts.append(Cut(f"vcp_{name}", "vcp", load.name, name, f"G_{load.name}", ""))
    if variant.controller == "linear" and sum(isinstance(a, SeriesElasticActuator) for a in variant.actuators) != 1:
        raise variant_error(variant, ("controller",), "controller 'linear' is the P-V design of one series elastic "
                            "actuator; the variant needs exactly one actuator of kind series_elastic_cylinder")
    for name, (i, link) in joints.items():
        if not link.joint.passive and name not in driven_by:
            raise variant_error(
                variant, ("links", i, "joint"),
                f"joint '{name}' has no actuator; add one under 'actuators' or set passive: true",
            )  # fmt: skip
    return SOG(variant, tuple(nodes), tuple(cuts), base)


def environment_name(load: str) -> str:
    """Name of the environment node at a series elastic actuator's load."""
    return f"{load}_environment"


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


def _check_transmission(variant: Variant, k: int, actuator, link: Link) -> None:
    """The piston position must stay strictly inside the stroke over the joint range."""
    limits = link.joint.limits
    stroke = actuator.cylinder.stroke
    linear_kinds = (LinearCylinderActuator, SeriesElasticActuator)
    expected_type = "prismatic" if isinstance(actuator, linear_kinds) else "revolute"
    if link.joint.type != expected_type:
        raise variant_error(
            variant, ("actuators", k, "kind"),
            f"a {actuator.kind} actuator drives a {expected_type} joint, but joint "
            f"'{link.joint.name}' is {link.joint.type}",
        )  # fmt: skip
    if isinstance(actuator, TriangleCylinderActuator):
        m = actuator.mount
        lo_len, hi_len = abs(m.a - m.b), m.a + m.b
        closed = actuator.cylinder.closed_length
        for bound in (limits.lower, limits.upper):
            angle = bound + m.phi0
            length = math.sqrt(max(m.a**2 + m.b**2 - 2 * m.a * m.b * math.cos(angle), 0.0))
            x = length - closed
            if not 0.0 <= x <= stroke:
                raise variant_error(
                    variant, ("actuators", k, "mount"),
                    f"triangle cannot close over the joint range: at {link.joint.name} = "
                    f"{bound:g} rad the pin distance is {length:.4g} m, but the cylinder spans "
                    f"[{closed:.4g}, {closed + stroke:.4g}] m (triangle sides a = {m.a}, "
                    f"b = {m.b} allow [{lo_len:.4g}, {hi_len:.4g}] m)",
                )  # fmt: skip
        s_lo = math.sin(limits.lower + m.phi0)
        s_hi = math.sin(limits.upper + m.phi0)
        span = limits.upper - limits.lower
        crosses = s_lo * s_hi <= 0 or span + 1e-12 >= math.pi
        if crosses:
            raise variant_error(
                variant, ("actuators", k, "mount"),
                "the triangle passes a dead point (dL/dq = 0) inside the joint range; "
                "choose phi0 so that q + phi0 stays within (0, pi) or (-pi, 0)",
            )  # fmt: skip
    elif isinstance(actuator, (RackAndPinionActuator, HelicalRotaryActuator)):
        for bound in (limits.lower, limits.upper):
            x = stroke / 2 + actuator.gear_ratio * bound
            if not 0.0 < x < stroke:
                raise variant_error(
                    variant, ("actuators", k, "gear_ratio"),
                    f"at {link.joint.name} = {bound:g} rad the {_moving_part(actuator)} is at x = {x:.4g} m, "
                    f"outside the stroke (0, {stroke:g}) m; reduce the gear ratio or the limits "
                    f"(zero angle at mid-stroke)",
                )  # fmt: skip
    elif isinstance(actuator, linear_kinds):
        for bound in (limits.lower, limits.upper):
            x = actuator.offset + bound
            if not 0.0 <= x <= stroke:
                raise variant_error(
                    variant, ("actuators", k, "offset"),
                    f"at {link.joint.name} = {bound:g} m the piston is at x = {x:.4g} m, "
                    f"outside the stroke [0, {stroke:g}] m",
                )  # fmt: skip


def _check_pressures(variant: Variant) -> None:
    """Supply over tank by more than the two margins the certificate samples within."""
    hyd = variant.hydraulics
    window = hyd.supply_pressure - hyd.tank_pressure
    if window <= 2 * PRESSURE_MARGIN:
        hint = slip_hint(range_for("Hydraulics", "supply_pressure"), hyd.supply_pressure)
        raise variant_error(
            variant, ("hydraulics", "supply_pressure"),
            f"supply_pressure ({hyd.supply_pressure:g} Pa) exceeds tank_pressure ({hyd.tank_pressure:g} Pa) by "
            f"{window:g} Pa; expected more than {2 * PRESSURE_MARGIN:g} Pa (the valve inverse is certified for "
            f"chamber pressures {PRESSURE_MARGIN:g} Pa inside both){hint}",
        )  # fmt: skip


def _check_valve_capacity(variant: Variant, k: int, actuator, link: Link) -> None:
    """The valve at full opening must move the joint at a useful fraction of its velocity limit."""
    window = variant.hydraulics.supply_pressure - variant.hydraulics.tank_pressure
    piston_speed = actuator.valve.coefficient * math.sqrt(window / 2) / actuator.cylinder.area_a
    needed = _max_piston_rate(actuator, link) * link.joint.limits.velocity
    if piston_speed >= MIN_VALVE_SPEED_FRACTION * needed:
        return
    cylinder, valve = actuator.cylinder, actuator.valve
    suspects = [(("cylinder", "bore"), slip_hint(range_for("Cylinder", "bore"), cylinder.bore)),
                (("valve", "nominal_flow"), slip_hint(range_for("Valve", "nominal_flow"), valve.nominal_flow)),
                (("valve", "nominal_pressure_drop"),
                 slip_hint(range_for("Valve", "nominal_pressure_drop"), valve.nominal_pressure_drop))]  # fmt: skip
    field, hint = next(((f, h) for f, h in suspects if h), (("cylinder", "bore"), ""))
    unit = "rad/s" if link.joint.type == "revolute" else "m/s"
    raise variant_error(
        variant, ("actuators", k, *field),
        f"at full opening the valve moves the piston (bore {cylinder.bore:g} m) at most {piston_speed:.3g} m/s, "
        f"so joint '{link.joint.name}' at most {piston_speed / needed * link.joint.limits.velocity:.3g} {unit}, "
        f"under {MIN_VALVE_SPEED_FRACTION:.0%} of its velocity limit {link.joint.limits.velocity:g} {unit}{hint}",
    )  # fmt: skip


def _max_piston_rate(actuator, link: Link) -> float:
    """Largest |dx/dq| of the piston over the joint range (m per rad or m per m)."""
    if isinstance(actuator, TriangleCylinderActuator):
        m, limits = actuator.mount, link.joint.limits
        rates = []
        for i in range(65):
            angle = limits.lower + (limits.upper - limits.lower) * i / 64 + m.phi0
            length = math.sqrt(max(m.a**2 + m.b**2 - 2 * m.a * m.b * math.cos(angle), 1e-300))
            rates.append(abs(m.a * m.b * math.sin(angle)) / length)  # VDC_NOTES sec. 6: dL/dq
        return max(rates)
    if isinstance(actuator, (RackAndPinionActuator, HelicalRotaryActuator)):
        return actuator.gear_ratio
    return 1.0


def _moving_part(actuator) -> str:
    return "piston" if isinstance(actuator, HelicalRotaryActuator) else "rack"
