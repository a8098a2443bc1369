"""Walk the SOG and ask each subsystem for its equations (pipeline stage 3).

Velocities are propagated root to leaf (forward kernels), forces leaf to root
(backward kernels with the children's contributions summed in between), then every
actuator maps its joint's required torque to a valve command. The result is a plain
ordered plan; nothing here depends on a particular subsystem kind.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from vdc_compose.kinds.model import Copy, Kernel, Ref, Signal, SubsystemModel
from vdc_compose.kinds.protocol import BuildContext
from vdc_compose.kinds.registry import controller_kind, kind_of, kind_of_node
from vdc_compose.sog.graph import SOG, located


@dataclass(frozen=True)
class Accumulate:
    """``target += source`` between backward kernels (a child's force into its parent)."""

    target: Ref
    source: Ref


@dataclass(frozen=True)
class Derivation:
    sog: SOG
    prefix: str
    sample_time: float
    subsystems: tuple[SubsystemModel, ...]
    plan: tuple[Kernel | Accumulate | Copy, ...]  # in execution order
    sensors: tuple[Signal, ...]
    references: tuple[Signal, ...]
    controller: str = "vdc"  # else the tag of a controller kind without a certificate (kinds/registry.py)

    def subsystem(self, name: str) -> SubsystemModel:
        return next(s for s in self.subsystems if s.name == name)

    def with_subsystem(self, model: SubsystemModel) -> Derivation:
        """A copy with ``model`` in place of the subsystem of its name, its kernels in the plan too
        (the models are frozen: a stage or a test that changes one makes a new derivation)."""
        old = self.subsystem(model.name)
        swap = {id(a): b for a, b in zip(old.kernels, model.kernels, strict=True)}
        plan = tuple(swap.get(id(step), step) for step in self.plan)
        subsystems = tuple(model if s.name == model.name else s for s in self.subsystems)
        return dataclasses.replace(self, subsystems=subsystems, plan=plan)

    @property
    def kernels(self) -> tuple[Kernel, ...]:
        return tuple(step for step in self.plan if isinstance(step, Kernel))


def _shared_sensors(kinds) -> list[Signal]:
    """Variant-wide sensors (supply and tank pressure), once each, in the kinds' order."""
    return list({signal.name: signal for kind in kinds for signal in kind.shared_sensors}.values())


def _derive_controller(sog: SOG, ctx: BuildContext) -> Derivation:
    """A controller kind other than the VDC plan (the P-V linear design): its one model."""
    kind = controller_kind(sog.variant.controller)
    model = located(sog.variant, kind.build, sog.variant, ctx)
    sensors = _with_pressure_ranges(sog, [*model.sensors, *_shared_sensors([kind])])
    return Derivation(sog, ctx.prefix, ctx.dt, (model,), tuple(model.kernels), tuple(sensors),
                      tuple(model.references), controller=sog.variant.controller)  # fmt: skip


VACUUM = -1.0e5  # Pa: a gauge pressure below this is a broken transmitter


def _with_pressure_ranges(sog: SOG, sensors: list[Signal]) -> list[Signal]:
    """Every pressure sensor (unit Pa) without a range of its own gets the physical range of
    the variant's hydraulics: from vacuum to twice the nominal supply pressure."""
    span = (VACUUM, 2.0 * sog.variant.hydraulics.supply_pressure)
    return [dataclasses.replace(s, range=span) if s.unit == "Pa" and s.range is None else s for s in sensors]


def derive(sog: SOG) -> Derivation:
    """Ask every node's kind for its model, then order the kernels: velocities root to leaf,
    forces leaf to root (children's forces summed into their parents), actuators last."""
    variant = sog.variant
    prefix = variant.name
    dt = 1.0 / variant.control.rate_hz
    ctx = BuildContext(sog, prefix, dt, variant.control.force_derivative_filter_hz, kind_of)
    if variant.controller != "vdc":
        return _derive_controller(sog, ctx)
    reference_kind = kind_of(variant.reference)
    kinds = {node.name: kind_of_node(node) for node in sog.nodes}
    models = {node.name: located(variant, kinds[node.name].build, node.model, ctx) for node in sog.nodes}
    for kind in dict.fromkeys(kinds.values()):  # cross-node wiring (passive chains), once per kind
        if kind.finish is not None:
            models = {**models, **located(variant, kind.finish, models, ctx)}
    reference_model = located(variant, reference_kind.build, variant.reference, ctx)

    def role(name: str) -> list[SubsystemModel]:
        return [models[n.name] for n in sog.nodes if kinds[n.name].role == name]

    (base,) = role("base")
    links = [models[link.name] for link in sog.links_root_to_leaf()]
    tools, environments, actuators = role("tool"), role("environment"), role("actuator")
    parent = {cut.driven: cut.driving for cut in sog.cuts if cut.kind == "vcp"}

    plan: list[Kernel | Accumulate | Copy] = [
        Copy(target, source, i) for target, sources in base.gathers for i, source in enumerate(sources)
    ]
    plan += base.kernels
    plan += [Copy(target, source, i) for target, sources in reference_model.gathers
             for i, source in enumerate(sources)]  # fmt: skip
    plan += reference_model.kernels
    plan += [Copy(target, source, 0, i) for target, source, i in reference_model.scatters]
    # (a passive chain's constraint solve runs just before its first link's forward kernel)
    plan += [k for m in (*links, *tools) for k in m.kernels if k.role in ("passive_chain", "forward")]
    plan += [k for m in (*links, *tools) for k in m.kernels if k.role == "adapt"]
    # Leaf to root: the leaves hung from a link (tool objects, environment cuts) before the links.
    for model in (*tools, *environments, *reversed(links)):
        plan += [k for k in model.kernels if k.role == "backward"]
        if parent[model.name] != sog.root:
            plan.append(Accumulate(Ref("buffer", parent[model.name], "child_sum", 6),
                                   Ref("buffer", model.name, "to_parent", 6)))  # fmt: skip
    plan += [k for m in actuators for k in m.kernels if k.role == "control"]
    plan += [k for m in actuators for k in m.kernels if k.role != "control"]

    ordered = (base, reference_model, *links, *tools, *environments, *actuators)
    sensors = [s for m in ordered for s in m.sensors]
    sensors += _shared_sensors([*kinds.values(), reference_kind])
    sensors = _with_pressure_ranges(sog, sensors)
    references = [s for m in ordered for s in m.references]
    return Derivation(sog, prefix, dt, ordered, tuple(plan), tuple(sensors), tuple(references))
