"""Data of the stability certificate: ledger terms, identities, conditions (thesis eq. 3.1).

Each subsystem kind states, in its own module, the terms its accompanying function's
derivative produces (its *port ledger*) and the identities and sufficient conditions
that justify them. ``prove/`` checks them and the graph-level cancellation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import casadi as ca
import numpy as np

TermKind = Literal["vpf", "port"]


@dataclass(frozen=True)
class Term:
    """A signed power term: ``vpf`` p at a cut (thesis eq. 3.1) or an actuator ``port``."""

    kind: TermKind
    cut: str  # cut name in the SOG, e.g. "vcp_lift" or "port_lift"
    sign: int  # +1 at the driven side, -1 at the driving side

    @property
    def label(self) -> str:
        return f"{'+' if self.sign > 0 else '-'}{'p' if self.kind == 'vpf' else 'port'}[{self.cut}]"


@dataclass(frozen=True)
class Identity:
    """``residual(inputs) == 0``, decided exactly (vdc_compose.exact) or, where it cannot
    be, tested on random samples at a relative tolerance.

    ``function`` maps the sampled inputs to two vectors: the residual and the size of the
    terms it balances (for a relative tolerance).
    """

    name: str
    function: ca.Function
    sample: Callable[[np.random.Generator], list[np.ndarray]]
    tolerance: float = 1e-9
    inexact: str = ""  # why the identity holds only approximately (then only the floating-point test applies)


@dataclass(frozen=True)
class Condition:
    """A sufficient condition of the proof, evaluated on the nominal parameters."""

    name: str
    holds: bool
    detail: str


@dataclass
class Ledger:
    subsystem: str
    kind: str
    terms: list[Term] = field(default_factory=list)
    dissipation: list[str] = field(default_factory=list)  # the negative-definite terms
    identities: list[Identity] = field(default_factory=list)
    conditions: list[Condition] = field(default_factory=list)
    boundary: list[str] = field(default_factory=list)  # why boundary terms vanish
    assumptions: list[str] = field(default_factory=list)  # taken from the reference, not proven here


def symbols_for(function: ca.Function, tag: str) -> dict[str, ca.SX]:
    """One SX symbol per input of ``function``, named ``tag.input``."""
    return {
        function.name_in(i): ca.SX.sym(f"{tag}.{function.name_in(i)}", function.size1_in(i))
        for i in range(function.n_in())
    }


def call(function: ca.Function, inputs: dict[str, ca.SX]) -> dict[str, ca.SX]:
    """Call a kernel symbolically by input name; every input must be given."""
    missing = [function.name_in(i) for i in range(function.n_in()) if function.name_in(i) not in inputs]
    if missing:
        raise KeyError(f"{function.name()}: inputs not given: {', '.join(missing)}")
    return function.call({k: v for k, v in inputs.items() if k in function.name_in()})


def identity_function(name: str, free: list[ca.SX], residual: ca.SX, magnitude: ca.SX) -> ca.Function:
    return ca.Function(name.replace(" ", "_")[:60] or "identity", free, [residual, magnitude])


def condition_positive(name: str, values, what: str) -> Condition:
    values = np.atleast_1d(np.asarray(values, dtype=float))
    ok = bool(np.all(np.isfinite(values)) and np.all(values > 0))
    return Condition(name, ok, f"{what} = {np.array2string(values, precision=4)} must be > 0")


def condition_bounds(name: str, nominal, lower, upper) -> Condition:
    nominal, lower, upper = (np.asarray(v, dtype=float) for v in (nominal, lower, upper))
    ordered = bool(np.all(lower < upper))
    inside = bool(np.all(lower <= nominal) and np.all(nominal <= upper))
    detail = "lower < upper elementwise and the nominal value inside"
    if not ordered:
        bad = np.flatnonzero(lower >= upper)
        detail = f"bounds inverted at element(s) {bad.tolist()}: lower >= upper"
    elif not inside:
        bad = np.flatnonzero((nominal < lower) | (nominal > upper))
        detail = f"nominal value outside its bounds at element(s) {bad.tolist()}"
    return Condition(name, ordered and inside, detail)


def element_holds(requirement: str, value: float) -> bool:
    """Whether one finite element meets a per-element requirement (protocol.REQUIREMENTS)."""
    return {
        "finite": True,
        "> 0": value > 0,
        ">= 0": value >= 0,
        "0 or 1": value in (0.0, 1.0),
        "-1 or 1": value in (-1.0, 1.0),
        "in [0, 1)": 0 <= value < 1,
        "rotation matrix": True,  # a property of the whole array: is_rotation
    }[requirement]


ROTATION_TOLERANCE = 1e-6  # |R^T R - I| and |det R - 1| elementwise, as init() checks


def is_rotation(values) -> bool:
    """A 3x3 column-major array is a proper rotation (orthonormal, det +1) within tolerance."""
    r = np.asarray(values, dtype=float).reshape(3, 3, order="F")
    return bool(np.all(np.abs(r.T @ r - np.eye(3)) <= ROTATION_TOLERANCE)
                and abs(np.linalg.det(r) - 1) <= ROTATION_TOLERANCE)  # fmt: skip


def requirement_conditions(model) -> list[Condition]:
    """The sufficient conditions a subsystem's parameters state (signs, switches, projection
    bounds), evaluated on the nominal values; init() checks the same list at run time."""
    conditions = []
    for p in model.params:
        wanted = p.element_requirements
        if all(r == "finite" for r in wanted):
            continue
        values = np.asarray(p.default, dtype=float)
        ok = bool(np.all(np.isfinite(values)))
        if ok and "rotation matrix" in wanted:
            ok = is_rotation(values)
        ok = ok and all(element_holds(r, v) for r, v in zip(wanted, values))
        shown = wanted[0] if len(set(wanted)) == 1 else ", ".join(wanted)
        label = p.condition or f"{p.name} {shown}" if shown != "rotation matrix" else f"{p.name} is a rotation"
        conditions.append(Condition(f"{model.name}: {label}", ok,
                                    f"{p.name} = {np.array2string(values, precision=4)} must be {shown}"))  # fmt: skip
    for b in model.bounds:
        nominal, lower, upper = (model.param(name).default for name in (b.nominal, b.lower, b.upper))
        conditions.append(condition_bounds(f"{model.name}: {b.nominal} projection bounds", nominal, lower, upper))
    return conditions
