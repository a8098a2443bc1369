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
    """A field should lie in [low, high] ``unit``; ``slips`` are the likely mistakes (one is
    named when the converted value lands inside the range).

    Written as metadata on the field it belongs to, in the model that declares the field
    (``bore: Annotated[Positive, PlausibleRange(0.005, 0.5, "m", (MM, CM))]``), so a kind's
    module carries its own ranges and this module names no model.
    """

    low: float
    high: float
    unit: str
    slips: tuple[Slip, ...] = ()
    measure: Literal["value", "norm"] = "value"  # of a number, or of a vector's length


# Joint limits depend on the joint type, so they are checked beside the fields (on |limit|).
REVOLUTE_LIMIT = PlausibleRange(0.0, 2 * math.pi, "rad", (DEGREES,))
PRISMATIC_LIMIT = PlausibleRange(0.0, 50.0, "m", (MM, CM))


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


def range_for(model: type[BaseModel], field: str) -> PlausibleRange:
    """The plausible range declared on ``model.field`` (KeyError when it declares none)."""
    found = [m for m in model.model_fields[field].metadata if isinstance(m, PlausibleRange)]
    if not found:
        raise KeyError(f"{model.__name__}.{field} declares no plausible range")
    return found[0]


def declared_ranges(model: type[BaseModel]) -> Iterator[tuple[str, PlausibleRange]]:
    """Every ``(field, range)`` ``model`` declares, in field order."""
    for field, info in model.model_fields.items():
        for entry in info.metadata:
            if isinstance(entry, PlausibleRange):
                yield field, entry


def _walk(model: BaseModel, path: tuple) -> Iterator[PlausibilityWarning]:
    for field, entry in declared_ranges(type(model)):
        value = getattr(model, field)
        measured = math.sqrt(sum(v * v for v in value)) if entry.measure == "norm" else value
        reason = check_value(entry, measured)
        if reason:
            what = "its length " if entry.measure == "norm" else ""
            yield PlausibilityWarning((*path, field), what + reason)
    if type(model).__name__ == "Joint":  # the variant schema's joint (imported by it, so named)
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
