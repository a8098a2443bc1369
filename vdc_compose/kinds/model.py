"""The small protocol every subsystem kind implements, as plain data.

A subsystem declares its run-time parameters, persistent state, signals and CasADi
kernels; each kernel argument names where its value lives (a parameter, a sensor, a
state element, or a buffer written by another kernel). ``derive.py`` only orders the
kernels; ``codegen`` turns the references into C expressions. Nothing here knows about
a particular kind.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import casadi as ca

# The subsystem that owns the reference laws and the required joint velocities they write
# (kinds/references/); a name variants may not use (variant/names.py).
REFERENCES_SUBSYSTEM = "references"

# "adaptive" reads the adapted estimate ``state.<field>_hat`` when the 0/1 parameter
# ``<field>_adapt`` is set, else the nominal ``param.<field>`` (adaptation switch per group).
Source = Literal["param", "sensor", "reference", "state", "buffer", "adaptive", "base"]


# What init() requires of each element of a parameter, beyond being finite (the
# certificate's sufficient conditions and the schema's physical ranges, in one place).
FINITE = "finite"
POSITIVE = "> 0"
NONNEGATIVE = ">= 0"
SWITCH = "0 or 1"
SIGN = "-1 or 1"
POLE = "in [0, 1)"
ROTATION = "rotation matrix"  # the whole array: orthonormal, det +1
REQUIREMENTS = (FINITE, POSITIVE, NONNEGATIVE, SWITCH, SIGN, POLE, ROTATION)


@dataclass(frozen=True)
class Param:
    """A run-time tunable parameter (array of ``size`` reals) with its default value and
    what init() requires of it (one of REQUIREMENTS, or one per element)."""

    name: str
    default: tuple[float, ...]
    unit: str
    description: str
    requires: str | tuple[str, ...] = FINITE
    condition: str = ""  # the certificate's name for the requirement ("K_A positive definite")

    def __post_init__(self) -> None:
        wanted = (self.requires,) if isinstance(self.requires, str) else self.requires
        if any(r not in REQUIREMENTS for r in wanted) or (
            not isinstance(self.requires, str) and len(self.requires) != self.size
        ):
            raise ValueError(f"parameter {self.name}: bad requirement {self.requires!r}")

    @property
    def size(self) -> int:
        return len(self.default)

    @property
    def element_requirements(self) -> tuple[str, ...]:
        """The requirement of each element."""
        return (self.requires,) * self.size if isinstance(self.requires, str) else self.requires

    @property
    def positive(self) -> bool:
        """Every element must be > 0 (kept for readers of the old manifest field)."""
        return all(r == POSITIVE for r in self.element_requirements)


@dataclass(frozen=True)
class Bounds:
    """Projection bounds of an adaptation group: ``lower < upper`` elementwise and the
    nominal inside, both required by init() and by the certificate."""

    nominal: str
    lower: str
    upper: str


@dataclass(frozen=True)
class StateVar:
    """Persistent controller state, set by init() from a parameter or to zero."""

    name: str
    size: int
    init_from_param: str | None
    description: str


@dataclass(frozen=True)
class Signal:
    """An input or output signal named as in DESIGN.md (``q.lift``, ``u.lift_cylinder``)."""

    name: str
    unit: str
    description: str
    # physical range of a sensor [low, high]: outside it the step raises sensor_range
    range: tuple[float, float] | None = None

    @property
    def c_name(self) -> str:
        return self.name.replace(".", "_")


@dataclass(frozen=True)
class Ref:
    """Where a kernel argument or result lives: ``source`` + owning subsystem + field."""

    source: Source
    owner: str
    field: str
    size: int = 1


@dataclass(frozen=True)
class Kernel:
    """A CasADi function and where each of its inputs comes from / outputs go to."""

    role: str  # "forward", "adapt", "backward", "control"
    function: ca.Function
    args: tuple[Ref, ...]
    results: tuple[Ref, ...]
    # Optional switch: the kernel runs only when this 0/1 parameter is set; otherwise
    # ``otherwise = (target, source)`` is copied (e.g. theta_next <- theta).
    enabled_by: Ref | None = None
    otherwise: tuple[Ref, Ref] | None = None


@dataclass(frozen=True)
class OutputCopy:
    """An output signal taken from one element of a buffer or state array."""

    signal: Signal
    ref: Ref
    index: int = 0


@dataclass(frozen=True)
class StatusFlag:
    """A kernel flag (a 0/1 real in a buffer) that sets a status bit when raised."""

    ref: Ref
    index: int
    bit: str


@dataclass(frozen=True)
class StateCommit:
    """After a valid step, ``state <- buffer`` (adaptation, filters)."""

    state: Ref
    buffer: Ref


@dataclass(frozen=True)
class Copy:
    """``target[target_index] = source[source_index]`` in the glue (gather or scatter)."""

    target: Ref
    source: Ref
    target_index: int = 0
    source_index: int = 0


# The parts of a subsystem's contribution, in field order (SubsystemModel and ModelBuilder).
PARTS = ("params", "state", "sensors", "references", "outputs", "kernels", "flags", "commits", "gathers", "scatters")


@dataclass(frozen=True)
class SubsystemModel:
    """Everything one subsystem contributes to the generated controller (immutable: a stage
    that changes a model makes a new one with ``replace``)."""

    name: str
    kind: str
    params: tuple[Param, ...] = ()
    state: tuple[StateVar, ...] = ()
    sensors: tuple[Signal, ...] = ()
    references: tuple[Signal, ...] = ()
    outputs: tuple[OutputCopy, ...] = ()
    kernels: tuple[Kernel, ...] = ()
    flags: tuple[StatusFlag, ...] = ()
    commits: tuple[StateCommit, ...] = ()
    gathers: tuple[tuple[Ref, tuple[Ref, ...]], ...] = ()  # before its kernels
    scatters: tuple[tuple[Ref, Ref, int], ...] = ()  # after its kernels

    def __post_init__(self) -> None:
        for part in PARTS:  # any sequence given (a builder's lists) is stored as a tuple
            object.__setattr__(self, part, tuple(getattr(self, part)))
        object.__setattr__(self, "gathers", tuple((target, tuple(sources)) for target, sources in self.gathers))

    def param(self, name: str) -> Param:
        return next(p for p in self.params if p.name == name)

    def replace(self, **changes) -> SubsystemModel:
        """A copy with ``changes`` (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    @property
    def bounds(self) -> list[Bounds]:
        """The projection groups: every ``X`` with parameters ``X_lower`` and ``X_upper``
        (adaptation.adaptation_params and the backlash inverse name them so)."""
        names = {p.name for p in self.params}
        return [Bounds(p.name, f"{p.name}_lower", f"{p.name}_upper") for p in self.params
                if f"{p.name}_lower" in names and f"{p.name}_upper" in names]  # fmt: skip


@dataclass
class ModelBuilder:
    """A kind's ``build`` fills one of these and returns ``freeze()``: the mutable half of a model."""

    name: str
    kind: str
    params: list[Param] = field(default_factory=list)
    state: list[StateVar] = field(default_factory=list)
    sensors: list[Signal] = field(default_factory=list)
    references: list[Signal] = field(default_factory=list)
    outputs: list[OutputCopy] = field(default_factory=list)
    kernels: list[Kernel] = field(default_factory=list)
    flags: list[StatusFlag] = field(default_factory=list)
    commits: list[StateCommit] = field(default_factory=list)
    gathers: list[tuple[Ref, list[Ref]]] = field(default_factory=list)
    scatters: list[tuple[Ref, Ref, int]] = field(default_factory=list)

    def freeze(self) -> SubsystemModel:
        return SubsystemModel(self.name, self.kind, *(getattr(self, part) for part in PARTS))

    def merge(self, part: SubsystemModel) -> None:
        """Append a fragment another kind contributes (its parts, in order) to this builder."""
        for name in PARTS:
            getattr(self, name).extend(getattr(part, name))


def ref_param(owner: str, name: str, size: int = 1) -> Ref:
    return Ref("param", owner, name, size)


def ref_buffer(owner: str, name: str, size: int = 1) -> Ref:
    return Ref("buffer", owner, name, size)


def ref_state(owner: str, name: str, size: int = 1) -> Ref:
    return Ref("state", owner, name, size)


def ref_signal(source: Source, signal: str) -> Ref:
    return Ref(source, "", signal, 1)


def kernel_function(name: str, inputs: list[ca.SX], outputs: list[ca.SX], input_names: list[str],
                    output_names: list[str]) -> ca.Function:
    """A CasADi function with dense outputs (the glue reads every element of a buffer;
    CasADi's C writes only structural nonzeros, so a sparse output would be compressed)."""
    return ca.Function(name, inputs, [ca.densify(o) for o in outputs], input_names, output_names, {"cse": True})
