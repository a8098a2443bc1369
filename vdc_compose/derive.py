"""Walk the SOG and ask each subsystem for its equations (pipeline stage 3).

Velocities are propagated root to leaf (forward kernels), forces leaf to root
(backward kernels with the children's contributions summed in between), then every
actuator maps its joint's required torque to a valve command. The result is a plain
ordered plan; nothing here depends on a particular subsystem kind.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from vdc_compose.sog.graph import SOG
from vdc_compose.subsystems import (
    cylinder_actuator,
    fixed_base,
    floating_base,
    passive_chain,
    rigid_link,
    series_elastic,
    tool_object,
)
from vdc_compose.subsystems import references as reference_laws
from vdc_compose.subsystems.protocol import Copy, Kernel, Ref, Signal, SubsystemModel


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
    controller: str = "vdc"  # "linear": the P-V design of a series elastic actuator (no certificate)

    def subsystem(self, name: str) -> SubsystemModel:
        return next(s for s in self.subsystems if s.name == name)

    @property
    def kernels(self) -> tuple[Kernel, ...]:
        return tuple(step for step in self.plan if isinstance(step, Kernel))


BASES = {"fixed": fixed_base.build, "floating": floating_base.build}


def _build_actuator(actuator, sog: SOG, prefix: str, dt: float):
    link = sog.link_of_joint(actuator.joint)
    filter_hz = sog.variant.control.force_derivative_filter_hz
    if actuator.kind == "series_elastic_cylinder":
        return series_elastic.build(actuator, link, prefix, dt, filter_hz)
    return cylinder_actuator.build(actuator, link, prefix, dt, filter_hz)


def _derive_linear(sog: SOG, prefix: str, dt: float) -> Derivation:
    """The P-V linear controller of a series elastic actuator: one kernel, no VDC plan."""
    actuator = next(a for a in sog.variant.actuators if a.kind == "series_elastic_cylinder")
    model = series_elastic.build_linear(actuator, sog.link_of_joint(actuator.joint), prefix, dt)
    sensors = _with_pressure_ranges(
        sog, [*model.sensors, *(Signal(name, "Pa", text) for name, text in cylinder_actuator.SHARED_SENSORS)]
    )
    return Derivation(sog, prefix, dt, (model,), tuple(model.kernels), tuple(sensors), tuple(model.references),
                      controller="linear")


def _with_pressure_ranges(sog: SOG, sensors: list[Signal]) -> list[Signal]:
    """Every pressure sensor (unit Pa) gets the physical range of the variant's hydraulics."""
    span = cylinder_actuator.pressure_range(sog.variant.hydraulics.supply_pressure)
    return [dataclasses.replace(s, range=span) if s.unit == "Pa" and s.range is None else s for s in sensors]


def derive(sog: SOG) -> Derivation:
    variant = sog.variant
    prefix = variant.name
    dt = 1.0 / variant.control.rate_hz
    if variant.controller == "linear":
        return _derive_linear(sog, prefix, dt)
    base = BASES[variant.base.kind](variant.base, prefix)
    links = sog.links_root_to_leaf()
    reference_model = reference_laws.build(variant, links, prefix)
    link_models = [rigid_link.build(link, link.parent, prefix, dt) for link in links]
    # The tool object hangs at a leaf: forward after the links, backward before them.
    tool_models = [tool_object.build(variant.tool, prefix, dt)] if variant.tool is not None else []
    passive_chain.attach(variant, links, link_models, tool_models[0] if tool_models else None, prefix)
    actuator_models = [_build_actuator(actuator, sog, prefix, dt) for actuator in variant.actuators]
    environment_models = [series_elastic.build_environment(a, sog.link_of_joint(a.joint), prefix)
                          for a in variant.actuators if a.kind == "series_elastic_cylinder"]  # fmt: skip

    plan: list[Kernel | Accumulate | Copy] = [
        Copy(target, source, i) for target, sources in base.gathers for i, source in enumerate(sources)
    ]
    plan += base.kernels
    plan += [Copy(target, source, i) for target, sources in reference_model.gathers
             for i, source in enumerate(sources)]  # fmt: skip
    plan += reference_model.kernels
    plan += [Copy(target, source, 0, i) for target, source, i in reference_model.scatters]
    # (a passive chain's constraint solve runs just before its first link's forward kernel)
    plan += [k for m in (*link_models, *tool_models) for k in m.kernels if k.role in ("passive_chain", "forward")]
    plan += [k for m in (*link_models, *tool_models) for k in m.kernels if k.role == "adapt"]
    for model in tool_models:
        plan += [k for k in model.kernels if k.role == "backward"]
        plan.append(Accumulate(Ref("buffer", variant.tool.parent, "child_sum", 6),
                               Ref("buffer", model.name, "to_parent", 6)))  # fmt: skip
    for model in environment_models:  # the load's environment cut {G}: its ^G F_r into the load's sum
        plan += model.kernels
        load = next(c.driving for c in sog.cuts if c.driven == model.name)
        plan.append(Accumulate(Ref("buffer", load, "child_sum", 6), Ref("buffer", model.name, "to_parent", 6)))
    for link, model in reversed(list(zip(links, link_models))):
        plan += [k for k in model.kernels if k.role == "backward"]
        if link.parent != variant.base.name:
            plan.append(
                Accumulate(Ref("buffer", link.parent, "child_sum", 6),
                           Ref("buffer", link.name, "to_parent", 6))
            )  # fmt: skip
    plan += [k for m in actuator_models for k in m.kernels if k.role == "control"]
    plan += [k for m in actuator_models for k in m.kernels if k.role != "control"]

    models = (base, reference_model, *link_models, *tool_models, *environment_models, *actuator_models)
    sensors = [s for m in models for s in m.sensors]
    sensors += [Signal(name, "Pa", text) for name, text in cylinder_actuator.SHARED_SENSORS]
    sensors = _with_pressure_ranges(sog, sensors)
    references = [s for m in models for s in m.references]
    return Derivation(sog, prefix, dt, models, tuple(plan), tuple(sensors), tuple(references))
