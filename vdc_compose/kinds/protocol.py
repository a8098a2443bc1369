"""The one ``Kind`` protocol: everything the pipeline needs of a subsystem kind, as data.

A kind is a module under ``vdc_compose/kinds/`` that ends with ``KIND = Kind(...)`` and is
listed by one line in ``registry.py``. ``derive``, ``prove``, ``sog``, the loader and the plants
ask the registry for the kind of a node or a YAML entry and call these fields; none of them
names a kind (STYLE.md: Pinocchio's generic passes over ``model.joints[i]``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import casadi as ca

from vdc_compose.kinds.model import Signal, SubsystemModel

# Where a kind sits in the controller: the plan of derive.py is ordered by role, never by kind.
Role = Literal["base", "reference", "link", "tool", "environment", "actuator", "controller"]
ROLES: tuple[Role, ...] = ("base", "reference", "link", "tool", "environment", "actuator", "controller")


class EntryError(ValueError):
    """A kind refuses a YAML entry: ``path`` is the field path in the variant (``("actuators", 2,
    "mount")``); the stage that asked (SOG, derive) turns it into a located VariantError."""

    def __init__(self, path: tuple[str | int, ...], message: str):
        super().__init__(message)
        self.path = path
        self.message = message


@dataclass(frozen=True)
class PlantMath:
    """The functions a kind's plant part computes with: floats (Python plant) or CasADi (compiled)."""

    sqrt: Callable
    sin: Callable
    cos: Callable
    fmax: Callable
    constant: Callable  # a number as the plant's scalar type


PYTHON_MATH = PlantMath(math.sqrt, math.sin, math.cos, max, float)
CASADI_MATH = PlantMath(ca.sqrt, ca.sin, ca.cos, ca.fmax, ca.SX)


@dataclass(frozen=True)
class PlantPart:
    """What the arm plant needs of an actuator: its transmission and its hydraulic figures.

    ``position(q) -> (x, dx/dq)``; the pressures act on ``area_*`` (force per pressure), the
    chambers fill at ``flow_area_* xdot`` (a cylinder: its piston areas for both; a motor: its
    torque and its flow displacement) and hold ``dead_volume_* + flow_area_* x``.
    """

    position: Callable
    area_a: float
    area_b: float
    flow_area_a: float
    flow_area_b: float
    stroke: float
    dead_volume_a: float
    dead_volume_b: float
    bulk_modulus: float
    leakage: float
    coulomb: float  # mean Coulomb friction [N or N m]
    viscous: float  # mean viscous friction [N s/m or N m s/rad]


@dataclass(frozen=True)
class BuildContext:
    """What ``Kind.build`` may read: the SOG (a read-only view), the variant's prefix and rates,
    and ``kind_of`` to ask the registry about another YAML entry (the reference stage asks the
    actuator of each joint for its joint reference)."""

    sog: Any
    prefix: str
    dt: float
    filter_hz: float
    kind_of: Callable[[Any], Kind]

    @property
    def variant(self):
        return self.sog.variant


@dataclass(frozen=True)
class ExtraNode:
    """A node a kind adds to the SOG beside its own (the HSEA's environment cut at its load)."""

    name: str
    kind: str  # registry name of the node's kind
    cut: str
    driving: str
    frame: str


ACTUATOR_PICTURE = {"actuator": ("#fce5cd", "ellipse", False, "actuator")}


@dataclass(frozen=True, eq=False)  # one object per kind: compared and hashed by identity
class Kind:
    """One subsystem kind. Only ``name``, ``role``, ``doc`` and ``build`` are required."""

    name: str  # registry key; also the model's ``kind`` and the ledger's
    role: Role
    doc: str  # one line for docs/kinds and ``vdc-compose schema``'s reader
    build: Callable[[Any, BuildContext], SubsystemModel]  # YAML entry -> model (one signature)
    ledger: Callable[[Any, Any], Any] | None = None  # (LedgerContext, node or model) -> Ledger
    schema: type | None = None  # the pydantic model of its YAML entry
    tag: str | None = None  # its ``kind:`` value in the YAML, where the entry is one of a union
    label: str = ""  # the node kind in the SOG picture and manifest.json (default: name)
    cut_identity: Callable[[Any, Any], Any] | None = None  # identity at the cut driving this node
    cut_terms: Callable[[Any, Any], list] | None = None  # the driving side's terms there (default -p[cut])
    check: Callable[[Any, int, Any, Any], None] | None = None  # SOG check (variant, index, entry, link)
    check_variant: Callable[[Any], None] | None = None  # a controller kind's whole-variant check
    extra_nodes: Callable[[Any, Any], list[ExtraNode]] | None = None  # (entry, driven link) -> nodes
    plant: Callable[[Any, PlantMath], PlantPart] | None = None  # (entry, math) -> its plant part
    # (link, entry, ctx) -> the part of the reference subsystem for its joint (merged by the law), or None
    joint_reference: Callable[[Any, Any, BuildContext], SubsystemModel | None] | None = None
    # after every build: (models, ctx) -> the models it replaces (cross-node wiring; models are frozen)
    finish: Callable[[dict[str, SubsystemModel], BuildContext], dict[str, SubsystemModel]] | None = None
    assumptions: tuple[str, ...] = ()  # stated in the certificate before the ledgers' own
    closing_assumptions: Callable[[Any], tuple[str, ...]] | None = None  # (variant) -> after them
    shared_sensors: tuple[Signal, ...] = ()  # variant-wide sensors it needs (supply, tank pressure)
    uncertified: str = ""  # a controller kind without a VDC proof: why
    moving_base: bool = False  # a base whose motion the plant must be given
    # SOG picture (sog/picture.py): role -> (fill colour, shape, dashed border, legend text), and
    # which role a node of this kind plays (default: its node label)
    pictures: dict[str, tuple[str, str, bool, str]] = field(default_factory=lambda: dict(ACTUATOR_PICTURE))
    picture_role: Callable[[Any], str] | None = None
    # A minimal variant (YAML, includes relative to variants/) for a kind no shipped variant
    # uses: the conformance suite (tests/kinds/test_conformance.py) composes and checks it.
    example: str = ""

    @property
    def node_label(self) -> str:
        return self.label or self.name
