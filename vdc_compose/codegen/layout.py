"""C layout of a derivation: structs, C expressions for kernel arguments, the step plan.

All decisions are made here in Python; the templates only print what this computes
(STYLE.md: keep templates dumb).
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field

from vdc_compose.codegen.fusion import Alternative
from vdc_compose.derive import Derivation
from vdc_compose.kinds.model import Copy, Kernel, Ref, Signal

STATUS_BITS = (
    ("not_initialized", "step called before a successful init (or with a NULL pointer)"),
    ("input_nonfinite", "a sensor or reference value is NaN or infinite"),
    ("pressure_range", "a chamber pressure is outside [p_t, p_s] (clamped)"),
    ("end_stop", "a piston is at or beyond an end stop (position clamped in the model)"),
    ("denominator", "a valve-inverse pressure drop or a transmission Jacobian was floored"),
    ("saturated", "a valve command was saturated to [-1, 1]"),
    ("output_nonfinite", "the computed command was not finite (the state restarts as init sets it)"),
    (
        "sensor_range",
        "a sensor value is outside its physical range (manifest inputs[].range: joint limits "
        "with a margin, pressures, spring compression, plausible base motion); informational",
    ),
    (
        "state_range",
        "the new state left its documented range (an estimate outside its bounds, a filter "
        "state beyond +-VDC_STATE_LIMIT); the state restarts as init sets it",
    ),
)
SAFE_BITS = ("not_initialized", "input_nonfinite", "output_nonfinite", "state_range")

# init()'s return codes, one per group of sufficient conditions (protocol.REQUIREMENTS and
# the projection bounds); checked in this order, the first failing group is returned.
INIT_CODES = (
    ("nonfinite", "finite", "a parameter is NaN or infinite"),
    ("not_positive", "> 0", "a parameter that must be > 0 is not (a gain, lambda, K_A, an area, a length, a mass)"),
    ("negative", ">= 0", "a parameter that must be >= 0 is negative (an adaptation rate, a dead volume)"),
    ("not_switch", "0 or 1", "a 0/1 switch (an adaptation flag) is neither 0 nor 1"),
    ("not_sign", "-1 or 1", "a sign parameter is neither -1 nor 1"),
    ("not_pole", "in [0, 1)", "a filter pole is outside [0, 1)"),
    ("not_rotation", "rotation matrix", "an origin rotation is not orthonormal with determinant +1 (1e-6)"),
    ("bounds_inverted", "lower < upper", "a projection lower bound is not below its upper bound"),
    ("nominal_outside", "in [lower, upper]", "a nominal value is outside its projection bounds"),
)
INIT_CODE = {requirement: code for code, (_, requirement, _) in enumerate(INIT_CODES, start=1)}
# C helper of each per-element requirement: true when every element of the array holds it
_CHECK_HELPER = {"finite": "all_finite", "> 0": "all_positive", ">= 0": "all_nonnegative", "0 or 1": "all_switches",
                 "-1 or 1": "all_signs", "in [0, 1)": "all_poles"}  # fmt: skip
STATE_MAGIC = 0x56444331  # "VDC1"


@dataclass(frozen=True)
class Field:
    name: str
    size: int
    unit: str
    description: str

    @property
    def decl(self) -> str:
        return f"VDC_REAL {self.name}[{self.size}];" if self.size > 1 else f"VDC_REAL {self.name};"


@dataclass(frozen=True)
class Struct:
    c_type: str
    member: str  # name of the member in the enclosing struct
    fields: tuple[Field, ...]


@dataclass(frozen=True)
class Call:
    function: str
    comment: str
    args: tuple[str, ...]
    results: tuple[str, ...]
    condition: str | None = None  # run only when true (an adaptation switch)
    # Where this call's argument and result pointers start in the state's tables (``arg``,
    # ``res``): set once by bind_tables, except the ``dynamic`` arguments (an estimate or
    # its nominal value, by a live switch), which the step sets on every tick.
    arg_offset: int = 0
    res_offset: int = 0
    dynamic: tuple[bool, ...] = ()


@dataclass(frozen=True)
class Assign:
    target: str
    source: str


@dataclass(frozen=True)
class Add:
    target: str
    source: str
    size: int


@dataclass
class CLayout:
    prefix: str
    upper: str
    param_structs: list[Struct] = field(default_factory=list)
    state_structs: list[Struct] = field(default_factory=list)
    buffer_structs: list[Struct] = field(default_factory=list)
    sensors: list[Signal] = field(default_factory=list)
    references: list[Signal] = field(default_factory=list)
    outputs: list[Signal] = field(default_factory=list)
    steps: list[Call | Add | Assign] = field(default_factory=list)
    zero_buffers: list[tuple[str, int]] = field(default_factory=list)
    # (C field, source, switch, nominal source): with a switch, the output reads the next
    # estimate while the group adapts and its nominal parameter while it does not
    output_copies: list[tuple[str, str, str | None, str | None]] = field(default_factory=list)
    flag_checks: list[tuple[str, str]] = field(default_factory=list)
    finite_checks: list[tuple[str, int, str | None, str | None]] = field(default_factory=list)
    commits: list[tuple[str, str, int, str | None]] = field(default_factory=list)  # state, buffer, size, switch
    # (index, switch, estimate, nominal, size) per switched adaptation group: on the tick the
    # switch turns on, the estimate restarts from the nominal value (glue.adapting[index])
    adapt_switches: list[tuple[int, str, str, str, int]] = field(default_factory=list)
    output_blocks: list[tuple[str | None, list[tuple[str, str, str | None]]]] = field(default_factory=list)
    probe_values: list[str] = field(default_factory=list)  # scalars the end check needs finite
    # C tests of the step's end, true when all is well: each committed buffer within its
    # documented range (estimates within their bounds, other states within +-VDC_STATE_LIMIT,
    # which implies finite), every other buffer an output reads finite. On a failure the
    # step tells output_nonfinite (finite_checks) from state_range.
    end_checks: list[str] = field(default_factory=list)
    sensor_ranges: list[tuple[str, str, str]] = field(default_factory=list)  # C field, low, high literals
    unranged_sensors: list[Signal] = field(default_factory=list)  # checked for finite values only
    state_inits: list[tuple[str, str | None, int]] = field(default_factory=list)
    init_checks: list[tuple[str, int]] = field(default_factory=list)  # C test true when it holds, code
    init_helpers: set[str] = field(default_factory=set)  # the static check functions init and step call
    init_codes: list[tuple[str, int, str]] = field(default_factory=list)  # NAME, code, meaning
    subsystem_files: list[str] = field(default_factory=list)
    trig_caches: list[tuple[str, str]] = field(default_factory=list)  # {value, sin, cos} buffer, parameter
    defaults: list[tuple[str, list[str]]] = field(default_factory=list)
    sz_arg: int = 0
    sz_res: int = 0
    sz_iw: int = 0
    sz_w: int = 0
    status_bits: list[tuple[str, int, str]] = field(default_factory=list)
    safe_mask_names: tuple[str, ...] = SAFE_BITS
    magic: int = STATE_MAGIC


def c_real(value: float) -> str:
    """Exact, deterministic C literal for a double (17 significant digits)."""
    text = repr(float(value))
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


def _expr(ref: Ref, derivation: Derivation) -> str:
    """C pointer expression for a kernel argument or result."""
    if ref.source == "sensor":  # the step's copy of the inputs: every pointer is into the state or params
        return f"&s->glue.sensors.{ref.field.replace('.', '_')}"
    if ref.source == "reference":
        return f"&s->glue.references.{ref.field.replace('.', '_')}"
    if ref.source == "param":
        return _pointer(f"p->{ref.owner}.{ref.field}", ref.size)
    if ref.source == "state":
        return _pointer(f"s->{ref.owner + '.' if ref.owner else ''}{ref.field}", ref.size)
    if ref.source == "buffer":
        return _pointer(f"s->buffers.{ref.owner}.{ref.field}", ref.size)
    if ref.source == "adaptive":
        nominal = _pointer(f"p->{ref.owner}.{ref.field}", ref.size)
        estimate = _pointer(f"s->{ref.owner}.{ref.field}_hat", ref.size)
        return f"(p->{ref.owner}.{ref.field}_adapt > {derivation.prefix.upper()}_HALF ? {estimate} : {nominal})"
    raise ValueError(f"unknown source {ref.source}")


def _lvalue(ref: Ref, index: int) -> str:
    """C lvalue of one element of a signal or buffer."""
    if ref.source in ("sensor", "reference"):
        return f"{'in' if ref.source == 'sensor' else 'ref'}->{ref.field.replace('.', '_')}"
    if ref.source == "buffer":
        base = f"s->buffers.{ref.owner}.{ref.field}"
        return f"{base}[{index}]" if ref.size > 1 else base
    raise ValueError(f"cannot copy {ref.source} values")


def _within_unrolled(values: str, lower: str, upper: str, size: int) -> str:
    """C test that every element is in [lower, upper], written out (no loop on the step's
    path; a NaN compares false): ``&`` of the comparisons, evaluated without branches."""
    index = (lambda name, i: f"{name}[{i}]") if size > 1 else (lambda name, i: name.lstrip("&"))
    terms = [f"({index(values, i)} >= {index(lower, i)}) & ({index(values, i)} <= {index(upper, i)})"
             for i in range(size)]  # fmt: skip
    return "(" + " &\n        ".join(terms) + ")"


def _pointer(lvalue: str, size: int) -> str:
    return lvalue if size > 1 else f"&{lvalue}"


def _init_checks(layout: CLayout, derivation: Derivation) -> None:
    """init()'s checks, in INIT_CODES order: every parameter finite, then each parameter's
    requirement, then the projection bounds ordered, then each nominal inside them."""
    finite, per_param, ordered, inside = [], [], [], []
    for model in derivation.subsystems:
        for p in model.params:
            lvalue = f"p->{model.name}.{p.name}"
            finite.append((f"all_finite({_pointer(lvalue, p.size)}, {p.size})", INIT_CODE["finite"]))
            wanted = p.element_requirements
            if len(set(wanted)) == 1:
                groups = [(wanted[0], _pointer(lvalue, p.size), p.size)]
            else:
                groups = [(r, f"&{lvalue}[{i}]", 1) for i, r in enumerate(wanted)]
            for requirement, pointer, size in groups:
                if requirement == "finite":
                    continue
                if requirement == "rotation matrix":
                    per_param.append((f"is_rotation({pointer})", INIT_CODE[requirement]))
                    layout.init_helpers.add("is_rotation")
                else:
                    per_param.append((f"{_CHECK_HELPER[requirement]}({pointer}, {size})", INIT_CODE[requirement]))
                    layout.init_helpers.add(_CHECK_HELPER[requirement])
        for b in model.bounds:
            size = model.param(b.nominal).size
            x, lower, upper = (_pointer(f"p->{model.name}.{n}", size) for n in (b.nominal, b.lower, b.upper))
            ordered.append((f"bounds_ordered({lower}, {upper}, {size})", INIT_CODE["lower < upper"]))
            inside.append((f"all_within({x}, {lower}, {upper}, {size})", INIT_CODE["in [lower, upper]"]))
            layout.init_helpers.update(("bounds_ordered", "all_within"))
    per_param.sort(key=lambda check: check[1])  # stable: struct order within a group
    layout.init_checks = finite + per_param + ordered + inside
    layout.init_codes = [(name.upper(), code, text) for code, (name, _, text) in enumerate(INIT_CODES, start=1)]


def parameter_requirements(model) -> dict[str, dict]:
    """Per parameter of ``model``, what init() requires (manifest.json "requires")."""
    out = {}
    for p in model.params:
        wanted = p.element_requirements
        uniform = len(set(wanted)) == 1
        entry: dict = {"requires": ["finite"] + ([wanted[0]] if uniform and wanted[0] != "finite" else [])}
        if not uniform:
            entry["element_requires"] = list(wanted)
        out[p.name] = entry
    for b in model.bounds:
        out[b.nominal]["requires"].append(f"in [{b.lower}, {b.upper}]")
        out[b.lower]["requires"].append(f"< {b.upper}")
        out[b.upper]["requires"].append(f"> {b.lower}")
    return out


def build_layout(derivation: Derivation, caches: tuple = ()) -> CLayout:
    """``caches``: trigonometry.TrigCache buffers the step refreshes when their parameter changes."""
    prefix = derivation.prefix
    layout = CLayout(prefix=prefix, upper=prefix.upper())
    layout.status_bits = [(name.upper(), i, text) for i, (name, text) in enumerate(STATUS_BITS)]
    buffers: dict[str, dict[str, int]] = {}
    written: set[tuple[str, str]] = set()
    # Buffers a switched-off kernel would leave unwritten: (owner, field) -> (switch, nominal).
    # The step reads the nominal parameter in their place instead of copying it every tick.
    switched: dict[tuple[str, str], tuple[str, str]] = {}
    for step in derivation.plan:
        step = step.adapting if isinstance(step, Alternative) else step
        if isinstance(step, Kernel) and step.enabled_by is not None:
            target, source = step.otherwise
            if target.source != "buffer" or source.source != "adaptive" or target.size != source.size:
                raise ValueError(f"{step.function.name()}: a switched kernel must replace a buffer by a nominal value")
            switch = f"p->{step.enabled_by.owner}.{step.enabled_by.field} > {layout.upper}_HALF"
            switched[(target.owner, target.field)] = (switch, f"p->{source.owner}.{source.field}")

    for model in derivation.subsystems:
        layout.subsystem_files.append(f"{prefix}_{model.name}")
        if model.params:
            layout.param_structs.append(Struct(
                f"{prefix}_{model.name}_params_t", model.name,
                tuple(Field(p.name, p.size, p.unit, p.description) for p in model.params)))  # fmt: skip
            for p in model.params:
                layout.defaults.append((f"{model.name}.{p.name}", [c_real(v) for v in p.default]))
        if model.state:
            layout.state_structs.append(Struct(
                f"{prefix}_{model.name}_state_t", model.name,
                tuple(Field(s.name, s.size, "", s.description) for s in model.state)))  # fmt: skip
            for s in model.state:
                source = f"p->{model.name}.{s.init_from_param}" if s.init_from_param else None
                layout.state_inits.append((f"s->{model.name}.{s.name}", source, s.size))
        for kernel in model.kernels:
            for ref in (*kernel.args, *kernel.results):
                if ref.source == "buffer":
                    buffers.setdefault(ref.owner, {})[ref.field] = ref.size
            written.update((r.owner, r.field) for r in kernel.results)
        for out in model.outputs:
            layout.outputs.append(out.signal)
            src = f"s->buffers.{out.ref.owner}.{out.ref.field}"
            suffix = f"[{out.index}]" if out.ref.size > 1 else ""
            switch, nominal = switched.get((out.ref.owner, out.ref.field), (None, None))
            layout.output_copies.append((out.signal.c_name, src + suffix, switch,
                                         nominal + suffix if nominal else None))  # fmt: skip
        for flag in model.flags:
            layout.flag_checks.append((_lvalue(flag.ref, flag.index), flag.bit.upper()))
        for commit in model.commits:
            state = f"s->{commit.state.owner}.{commit.state.field}"
            buf = f"s->buffers.{commit.buffer.owner}.{commit.buffer.field}"
            switch, nominal = switched.get((commit.buffer.owner, commit.buffer.field), (None, None))
            layout.commits.append((state, buf, commit.state.size, switch))
            group = next((b for b in model.bounds if f"{b.nominal}_hat" == commit.state.field), None)
            size = commit.state.size
            if switch is not None:
                layout.adapt_switches.append((len(layout.adapt_switches), switch, state, nominal, size))
            if group is not None:
                lower, upper = (_pointer(f"p->{model.name}.{n}", size) for n in (group.lower, group.upper))
                within = _within_unrolled(buf, lower, upper, size)
                if switch is not None:  # switched off: the step probes the nominal value it outputs
                    within = f"(!({switch}) || {within})"
                layout.end_checks.append(within)
            elif switch is not None:
                raise ValueError(f"{model.name}: a switched state {commit.state.field} needs projection bounds")
            else:
                layout.end_checks.append(f"all_bounded({_pointer(buf, size)}, {size})")
                layout.init_helpers.add("all_bounded")

    for step in derivation.plan:
        if isinstance(step, Copy):
            for ref in (step.target, step.source):
                if ref.source == "buffer":
                    buffers.setdefault(ref.owner, {})[ref.field] = ref.size
            written.add((step.target.owner, step.target.field))
    for cache in caches:  # sin/cos of a parameter, refreshed when it changes (trigonometry.py)
        buffers.setdefault(cache.buffer.owner, {})[cache.buffer.field] = cache.buffer.size
        written.add((cache.buffer.owner, cache.buffer.field))
        layout.trig_caches.append((f"s->buffers.{cache.buffer.owner}.{cache.buffer.field}",
                                   f"p->{cache.parameter.owner}.{cache.parameter.field}"))  # fmt: skip
    # Sums (a child's force into its parent) and buffers no kernel writes start at zero.
    for owner, fields in buffers.items():
        layout.buffer_structs.append(Struct(
            f"{prefix}_{owner}_buffers_t", owner,
            tuple(Field(name, size, "", "") for name, size in fields.items())))  # fmt: skip
        for name, size in fields.items():
            if (owner, name) not in written:
                layout.zero_buffers.append((f"s->buffers.{owner}.{name}", size))

    def call(step: Kernel, condition: str | None, adapting: bool | None = None) -> None:
        """One kernel call; ``adapting`` (one side of an Alternative) fixes the estimates or
        nominal values its switch selects, so those pointers are bound once too."""
        f = step.function
        for i in range(f.n_out()):  # the glue copies whole buffers: no compressed outputs
            if not f.sparsity_out(i).is_dense():
                raise ValueError(f"{f.name()}: output {f.name_out(i)} is sparse; use kernel_function")
        args, dynamic = [], []
        for r in step.args:
            fixed = adapting is not None and r.source == "adaptive" and switch_of == (r.owner, f"{r.field}_adapt")
            if fixed:
                where = f"s->{r.owner}.{r.field}_hat" if adapting else f"p->{r.owner}.{r.field}"
                args.append(_pointer(where, r.size))
            else:
                args.append(_expr(r, derivation))
            dynamic.append(r.source == "adaptive" and not fixed)
        # each call owns sz_arg/sz_res entries of the tables (CasADi uses those past its
        # inputs and outputs as scratch for nested calls)
        layout.steps.append(Call(
            f.name(), f"{step.role} kernel of {f.name()[len(prefix) + 1:]}", tuple(args),
            tuple(_expr(r, derivation) for r in step.results), condition,
            layout.sz_arg, layout.sz_res, tuple(dynamic)))  # fmt: skip
        layout.sz_arg += max(f.sz_arg(), 1)
        layout.sz_res += max(f.sz_res(), 1)
        layout.sz_iw = max(layout.sz_iw, f.sz_iw())
        layout.sz_w = max(layout.sz_w, f.sz_w())

    switch_of: tuple[str, str] | None = None
    for step in derivation.plan:
        if isinstance(step, Alternative):  # codegen/fusion.py: fused while adapting, plain otherwise
            switch_of = (step.adapting.enabled_by.owner, step.adapting.enabled_by.field)
            condition = f"p->{switch_of[0]}.{switch_of[1]} > {layout.upper}_HALF"
            call(step.adapting, condition, adapting=True)
            call(step.plain, f"!({condition})", adapting=False)
            switch_of = None
        elif isinstance(step, Kernel):
            condition = None
            if step.enabled_by is not None:
                condition = f"p->{step.enabled_by.owner}.{step.enabled_by.field} > {layout.upper}_HALF"
            call(step, condition)
        elif isinstance(step, Copy):
            layout.steps.append(Assign(_lvalue(step.target, step.target_index),
                                       _lvalue(step.source, step.source_index)))  # fmt: skip
        else:
            layout.steps.append(Add(
                f"s->buffers.{step.target.owner}.{step.target.field}",
                f"s->buffers.{step.source.owner}.{step.source.field}", step.target.size))  # fmt: skip

    layout.sensors = list(derivation.sensors)
    layout.sensor_ranges = [(s.c_name, c_real(s.range[0]), c_real(s.range[1])) for s in layout.sensors if s.range]
    layout.unranged_sensors = [s for s in layout.sensors if not s.range]
    layout.references = list(derivation.references)
    _init_checks(layout, derivation)
    # Everything the commit or the outputs read must be finite before it is used; each
    # buffer is checked once, whole.
    checked: dict[str, tuple[int, str | None]] = {buf: (size, switch) for _, buf, size, switch in layout.commits}
    for model in derivation.subsystems:
        for out in model.outputs:
            buffer = f"s->buffers.{out.ref.owner}.{out.ref.field}"
            if buffer not in checked:
                switch, nominal = switched.get((out.ref.owner, out.ref.field), (None, None))
                checked[buffer] = (out.ref.size, switch)
                size = out.ref.size
                if switch is not None:  # switched off, the output copies probe the nominal value
                    layout.end_checks.append(f"(!({switch}) || all_finite({_pointer(buffer, size)}, {size}))")
                elif size == 1:
                    layout.probe_values.append(buffer)
                else:
                    layout.probe_values += [f"{buffer}[{i}]" for i in range(size)]
    for name, source, switch, nominal in layout.output_copies:
        if layout.output_blocks and layout.output_blocks[-1][0] == switch:
            layout.output_blocks[-1][1].append((name, source, nominal))
        else:
            layout.output_blocks.append((switch, [(name, source, nominal)]))
    nominal_of = {f"s->buffers.{o}.{f}": n for (o, f), (_, n) in switched.items()}
    layout.finite_checks = [(buf, size, switch, nominal_of.get(buf)) for buf, (size, switch) in checked.items()]
    return read_switches_once(layout)


def read_switches_once(layout: CLayout) -> CLayout:
    """The layout with every test of an adaptation switch after the step's switch block read
    from ``glue.adapting[index]``, which that block sets on every tick to the switch's value:
    one compare of the parameter per switch and tick instead of one per use (kernel
    conditions, argument choices, end checks, output blocks, commits; up to five uses each).
    A switch without an ``adapting`` slot keeps its parameter test."""
    slots = {switch: f"s->glue.adapting[{index}]" for index, switch, *_ in layout.adapt_switches}
    if not slots:
        return layout
    pattern = re.compile("|".join(re.escape(switch) for switch in sorted(slots, key=len, reverse=True)))

    def sub(text):
        return None if text is None else pattern.sub(lambda m: slots[m.group(0)], text)

    steps = [dataclasses.replace(step, condition=sub(step.condition), args=tuple(sub(a) for a in step.args))
             if isinstance(step, Call) else step for step in layout.steps]  # fmt: skip
    return dataclasses.replace(
        layout, steps=steps, end_checks=[sub(c) for c in layout.end_checks],
        commits=[(state, buf, size, sub(switch)) for state, buf, size, switch in layout.commits],
        output_copies=[(name, src, sub(switch), nominal) for name, src, switch, nominal in layout.output_copies],
        output_blocks=[(sub(switch), copies) for switch, copies in layout.output_blocks],
        finite_checks=[(buf, size, sub(switch), nominal) for buf, size, switch, nominal in layout.finite_checks],
    )  # fmt: skip
