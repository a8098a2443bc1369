"""Plausible physical ranges for this machine class (hydraulic cranes and booms), as data.

A value outside its range is not impossible, but it usually is a unit slip (bar for Pa,
millimetres for metres, grams for kilograms, degrees for radians). ``plausibility_warnings``
walks a loaded variant and names each such field with the unit it probably was written in;
``vdc-compose compose/prove --strict`` turns the warnings into errors (docs/input-files.md).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Literal

from pydantic import BaseModel


@dataclass(frozen=True)
class Slip:
    """A unit a value may have been written in by mistake: ``factor`` converts it to SI."""

    name: str
    symbol: str
    factor: float


MM, CM = Slip("millimetres", "mm", 1e-3), Slip("centimetres", "cm", 1e-2)
BAR, MPA = Slip("bar", "bar", 1e5), Slip("MPa", "MPa", 1e6)
GRAMS, TONNES = Slip("grams", "g", 1e-3), Slip("tonnes", "t", 1e3)
DEGREES = Slip("degrees", "deg", math.pi / 180)
LITRES_PER_MINUTE = Slip("l/min", "l/min", 1e-3 / 60)
N_PER_MM = Slip("N/mm", "N/mm", 1e3)


@dataclass(frozen=True)
class PlausibleRange:
    """``model.field`` should lie in [low, high] ``unit``; ``slips`` are the likely mistakes
    (one is named when the converted value lands inside the range)."""

    model: str  # schema class name, e.g. "Cylinder"
    field: str
    low: float
    high: float
    unit: str
    slips: tuple[Slip, ...] = ()
    measure: Literal["value", "norm"] = "value"  # of a number, or of a vector's length


RANGES: tuple[PlausibleRange, ...] = (
    PlausibleRange("Hydraulics", "supply_pressure", 1.0e6, 60.0e6, "Pa", (BAR, MPA)),
    PlausibleRange("Hydraulics", "tank_pressure", 0.0, 5.0e6, "Pa"),
    PlausibleRange("Valve", "nominal_pressure_drop", 1.0e5, 20.0e6, "Pa", (BAR, MPA)),
    PlausibleRange("Valve", "nominal_flow", 1.0e-6, 0.05, "m^3/s", (LITRES_PER_MINUTE,)),
    PlausibleRange("Cylinder", "bore", 0.005, 0.5, "m", (MM, CM)),
    PlausibleRange("Cylinder", "rod", 0.0, 0.5, "m", (MM, CM)),
    PlausibleRange("Cylinder", "stroke", 0.005, 10.0, "m", (MM, CM)),
    PlausibleRange("Cylinder", "closed_length", 0.02, 15.0, "m", (MM, CM)),
    PlausibleRange("Cylinder", "bulk_modulus", 1.0e8, 2.5e9, "Pa", (BAR, MPA)),
    PlausibleRange("TriangleMount", "a", 0.01, 10.0, "m", (MM, CM)),
    PlausibleRange("TriangleMount", "b", 0.01, 10.0, "m", (MM, CM)),
    PlausibleRange("Origin", "xyz", 0.0, 50.0, "m", (MM, CM), measure="norm"),
    PlausibleRange("Inertial", "com", 0.0, 50.0, "m", (MM, CM), measure="norm"),
    PlausibleRange("Inertial", "mass", 0.1, 50_000.0, "kg", (GRAMS, TONNES)),
    PlausibleRange("Payload", "mass", 0.0, 50_000.0, "kg", (GRAMS,)),
    PlausibleRange("Payload", "com", 0.0, 50.0, "m", (MM, CM), measure="norm"),
    PlausibleRange("RackAndPinionActuator", "gear_ratio", 1.0e-3, 1.0, "m/rad", (MM,)),
    PlausibleRange("HelicalRotaryActuator", "gear_ratio", 1.0e-3, 1.0, "m/rad", (MM,)),
    PlausibleRange("RackAndPinionActuator", "rack_mass", 0.0, 5_000.0, "kg", (GRAMS,)),
    PlausibleRange("SeriesElasticActuator", "piston_mass", 0.1, 5_000.0, "kg", (GRAMS,)),
    PlausibleRange("SeriesSpring", "k_inner", 1.0e4, 1.0e10, "N/m", (N_PER_MM,)),
    PlausibleRange("SeriesSpring", "k_outer", 1.0e4, 1.0e10, "N/m", (N_PER_MM,)),
    PlausibleRange("ControlLoop", "rate_hz", 50.0, 100_000.0, "Hz"),
)
# Joint limits depend on the joint type, so they are checked beside the table (on |limit|).
REVOLUTE_LIMIT = PlausibleRange("Limits", "lower/upper", 0.0, 2 * math.pi, "rad", (DEGREES,))
PRISMATIC_LIMIT = PlausibleRange("Limits", "lower/upper", 0.0, 50.0, "m", (MM, CM))
_BY_MODEL: dict[str, list[PlausibleRange]] = {}
for _entry in RANGES:
    _BY_MODEL.setdefault(_entry.model, []).append(_entry)


@dataclass(frozen=True)
class PlausibilityWarning:
    path: tuple[str | int, ...]  # field path in the variant
    reason: str


def plausibility_warnings(variant: BaseModel) -> list[PlausibilityWarning]:
    """Every field of ``variant`` outside its plausible range, in document order."""
    return list(_walk(variant, ()))


def check_value(entry: PlausibleRange, value: float) -> str | None:
    """The warning text for ``value`` against ``entry``, or None when it is plausible."""
    if entry.low <= value <= entry.high:
        return None
    side, bound = ("below", entry.low) if value < entry.low else ("above", entry.high)
    text = f"{value:g} {entry.unit} is {side} the plausible {bound:g} {entry.unit} for this machine class"
    return text + slip_hint(entry, value)


def slip_hint(entry: PlausibleRange, value: float) -> str:
    """``; reads like <unit> (...)`` for the slips that would make ``value`` plausible, else ''."""
    if entry.low <= value <= entry.high:
        return ""
    fits = [s for s in entry.slips if entry.low <= value * s.factor <= entry.high]
    if not fits:
        return ""
    return "; reads like " + " or ".join(
        f"{s.name} ({value:g} {s.symbol} = {value * s.factor:.4g} {entry.unit})" for s in fits
    )


def range_for(model: str, field: str) -> PlausibleRange:
    """The table entry of ``model.field``."""
    return next(e for e in _BY_MODEL[model] if e.field == field)


def _walk(model: BaseModel, path: tuple) -> Iterator[PlausibilityWarning]:
    name = type(model).__name__
    for entry in _BY_MODEL.get(name, ()):
        value = getattr(model, entry.field)
        measured = math.sqrt(sum(v * v for v in value)) if entry.measure == "norm" else value
        reason = check_value(entry, measured)
        if reason:
            what = "its length " if entry.measure == "norm" else ""
            yield PlausibilityWarning((*path, entry.field), what + reason)
    if name == "Joint":
        entry = REVOLUTE_LIMIT if model.type == "revolute" else PRISMATIC_LIMIT
        for bound in ("lower", "upper"):
            reason = check_value(entry, abs(getattr(model.limits, bound)))
            if reason:
                yield PlausibilityWarning((*path, "limits", bound), f"|{bound}| = " + reason)
    for field in type(model).model_fields:
        value = getattr(model, field)
        if isinstance(value, BaseModel):
            yield from _walk(value, (*path, field))
        elif isinstance(value, tuple):
            for i, item in enumerate(value):
                if isinstance(item, BaseModel):
                    yield from _walk(item, (*path, field, i))
