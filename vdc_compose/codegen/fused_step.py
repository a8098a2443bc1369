"""The fused emission mode (``compose --fuse``): the step's kernels as one CasADi function.

The modular mode (the default) emits one C file per subsystem and a step that calls each
kernel in plan order through pointer tables; a kind's kernel text is the same in every
variant (the C contract's modularity). The fused mode trades that modularity of the C
files for speed: the plan's kernel Functions are composed symbolically in plan order
(SX), with the sums and copies between them, into one function whose common
subexpressions CasADi eliminates across kernel boundaries (a link's rotation that its
actuator reads again, a regressor that the adapt law forms again, constants of a fixed
base). Intermediate buffers never leave the function; it writes only what the glue reads
after the kernels (outputs, flags, the next state).

Two functions when the variant has adaptation switches: ``<prefix>_fused_plain`` with
every group off (estimates are the nominal parameters, no adaptation law), run when no
switch is set, and ``<prefix>_fused_adapting`` with every law, run when any switch is set;
it reads each estimate or its nominal value through the same per-tick pointer choice the
modular step makes, and the buffer of a group switched off is ignored by the glue, which
reads the nominal value in its place as in the modular mode. Everything else of the step
is the modular glue unchanged: the public header, input checks and safe state, status
flags, the end checks, the commit, the parameter trigonometry caches (trigonometry.py).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json

import casadi as ca

from vdc_compose import __version__
from vdc_compose.codegen import rnea, tables
from vdc_compose.codegen.emit import Emission, _environment, _variant_file_label
from vdc_compose.codegen.kernels import MATH_FUNCTIONS, generate_subsystem_source
from vdc_compose.codegen.layout import SAFE_BITS, Call, CLayout, _expr, _pointer, build_layout, read_switches_once
from vdc_compose.codegen.names import check_generated_names
from vdc_compose.codegen.trigonometry import share_trigonometry
from vdc_compose.derive import Accumulate, Derivation
from vdc_compose.kinds.model import Copy, Kernel, Ref
from vdc_compose.sog.picture import to_dot, to_svg

FOLDER_SUFFIX = "-fused"  # OUT/<prefix>-fused/: never the modular folder
EMISSION = "fused"


class FusedEmissionError(ValueError):
    """The plan has a shape the fused mode does not compose (a buffer read before the plan
    writes it, a kernel result outside the buffers)."""


@dataclasses.dataclass(frozen=True)
class FusedFunction:
    function: ca.Function
    args: tuple[Ref, ...]  # one per input, in order (param, sensor, adaptive, buffer cache ...)
    results: tuple[Ref, ...]  # one per output: the buffers the glue reads
    kernels: tuple[str, ...]  # the plan's kernels it composes, in plan order
    adapting: bool


def fused_hash(digest: str) -> str:
    """The fused folder's input hash: the modular one, marked by the emission mode."""
    return hashlib.sha256(f"{digest}\0emission {EMISSION}".encode()).hexdigest()


def glue_reads(derivation: Derivation) -> list[tuple[str, str]]:
    """Buffers the glue reads after the kernels (outputs, flags, commits), in subsystem order."""
    keys: dict[tuple[str, str], None] = {}
    for model in derivation.subsystems:
        for out in model.outputs:
            keys[(out.ref.owner, out.ref.field)] = None
        for flag in model.flags:
            if flag.ref.source == "buffer":
                keys[(flag.ref.owner, flag.ref.field)] = None
        for commit in model.commits:
            keys[(commit.buffer.owner, commit.buffer.field)] = None
    return list(keys)


def _symbol_name(ref: Ref) -> str:
    text = f"{ref.source}_{ref.owner}_{ref.field}" if ref.owner else f"{ref.source}_{ref.field}"
    return "".join(c if c.isalnum() else "_" for c in text)


# Whole structs read through one pointer each: the parameters, and the step's copy of the
# sensors and references. Each is a struct of VDC_REAL members only (checked at compile time
# in <prefix>_fused.c), so a member is the element at its offset.
PACKED = {"param": "params", "sensor": "sensors", "reference": "references"}


def packing(layout: CLayout) -> dict[str, dict[tuple[str, str], int]]:
    """Source -> (owner, field) -> offset of its first element in the packed struct."""
    params, offset = {}, 0
    for struct in layout.param_structs:
        for f in struct.fields:
            params[(struct.member, f.name)] = offset
            offset += f.size
    return {"param": params,
            "sensor": {("", s.name): i for i, s in enumerate(layout.sensors)},
            "reference": {("", s.name): i for i, s in enumerate(layout.references)}}  # fmt: skip


def packed_sizes(layout: CLayout) -> dict[str, int]:
    return {"param": sum(f.size for st in layout.param_structs for f in st.fields), "sensor": len(layout.sensors),
            "reference": len(layout.references)}  # fmt: skip


def compose_plan(derivation: Derivation, plan: tuple, adapting: bool, zero: set, cached: set,
                 name: str, packs: dict | None = None, sizes: dict | None = None) -> FusedFunction:  # fmt: skip
    """The plan composed symbolically into one SX function with CSE.

    ``zero``: buffers the glue clears every tick (nothing in the plan writes them);
    ``cached``: buffers the glue fills itself (parameter trigonometry), read as inputs;
    ``packs``/``sizes`` (packing, packed_sizes): parameters, sensors and references read
    as one packed input each."""
    packs, sizes = packs or {}, sizes or {}
    inputs: dict[tuple[str, str, str], tuple[Ref, ca.SX]] = {}
    env: dict[tuple[str, str], ca.SX] = {}
    kernels: list[str] = []
    switched_off: set[tuple[str, str]] = set()

    def value(ref: Ref) -> ca.SX:
        if ref.source == "buffer":
            key = (ref.owner, ref.field)
            if key in env:
                return env[key]
            if key in zero:
                return ca.SX.zeros(ref.size)  # cleared by the glue every tick: a constant here
            if key not in cached:
                raise FusedEmissionError(f"{derivation.prefix}: buffer {ref.owner}.{ref.field} is read before the "
                                         "plan writes it; the fused mode cannot compose this plan")  # fmt: skip
        if ref.source == "adaptive" and not adapting:
            ref = Ref("param", ref.owner, ref.field, ref.size)  # every group off: the nominal value
        if ref.source in packs and (ref.owner, ref.field) in packs[ref.source]:
            pack = ("pack", "", PACKED[ref.source])
            if pack not in inputs:
                inputs[pack] = (Ref(ref.source, "", PACKED[ref.source], sizes[ref.source]),
                                ca.SX.sym(PACKED[ref.source], sizes[ref.source]))  # fmt: skip
            start = packs[ref.source][(ref.owner, ref.field)]
            return inputs[pack][1][start : start + ref.size]
        key3 = (ref.source, ref.owner, ref.field)
        if key3 not in inputs:
            inputs[key3] = (ref, ca.SX.sym(_symbol_name(ref), ref.size))
        elif inputs[key3][0].size != ref.size:
            raise FusedEmissionError(f"{derivation.prefix}: {ref.source} {ref.owner}.{ref.field} is read with two sizes")
        return inputs[key3][1]

    for step in plan:
        if isinstance(step, Kernel):
            if step.enabled_by is not None and not adapting:
                target, source = step.otherwise  # the glue reads the nominal value in its place
                env[(target.owner, target.field)] = value(source)
                switched_off.add((target.owner, target.field))
                continue
            f = step.function
            args = []
            for i, ref in enumerate(step.args):
                sparsity = f.sparsity_in(i)
                args.append(ca.SX(sparsity, value(ref)[: sparsity.nnz()]))  # the C kernel reads nnz values
            results = f.call(args)
            for ref, result in zip(step.results, results):
                if ref.source != "buffer":
                    raise FusedEmissionError(f"{f.name()}: result {ref.field} is not a buffer")
                flat = ca.vec(ca.densify(result))  # column-major, as the C kernel writes it
                if flat.numel() != ref.size:
                    raise FusedEmissionError(f"{f.name()}: result {ref.field} has {flat.numel()} values, not {ref.size}")
                env[(ref.owner, ref.field)] = flat
            kernels.append(f.name())
        elif isinstance(step, Accumulate):
            env[(step.target.owner, step.target.field)] = value(step.target) + value(step.source)
        elif isinstance(step, Copy):
            key = (step.target.owner, step.target.field)
            if key not in env and key not in zero and key not in cached:
                # a gather fills the buffer element by element: an element never filled stays a
                # free symbol, which the function refuses below if anything reads it
                env[key] = ca.SX.sym(f"unwritten_{step.target.owner}_{step.target.field}", step.target.size)
            target = ca.SX(value(step.target))
            target[step.target_index] = value(step.source)[step.source_index]
            env[(step.target.owner, step.target.field)] = target
        else:
            raise FusedEmissionError(f"unknown plan step {type(step).__name__}")

    results, outputs = [], []
    for owner, field in glue_reads(derivation):
        key = (owner, field)
        if key not in env or key in switched_off:
            continue  # cleared by the glue, or read as the nominal value while switched off
        size = int(env[key].numel())
        results.append(Ref("buffer", owner, field, size))
        outputs.append(env[key])
    refs = [ref for ref, _ in inputs.values()]
    symbols = [symbol for _, symbol in inputs.values()]
    try:
        function = ca.Function(name, symbols, outputs, [_symbol_name(r) for r in refs],
                               [_symbol_name(r) for r in results], {"cse": True})  # fmt: skip
    except RuntimeError as error:  # a free symbol: a buffer element read before the plan writes it
        raise FusedEmissionError(f"{derivation.prefix}: the fused mode cannot compose this plan ({error})") from None
    return FusedFunction(function, tuple(refs), tuple(results), tuple(kernels), adapting)


def fused_functions(derivation: Derivation, plan: tuple, zero: set, cached: set,
                    layout: CLayout | None = None) -> list[FusedFunction]:  # fmt: skip
    """The plain function, and the adapting one if the plan has adaptation switches (with
    ``layout``, parameters, sensors and references packed)."""
    prefix = derivation.prefix
    extra = (packing(layout), packed_sizes(layout)) if layout is not None else ()
    switched = any(isinstance(s, Kernel) and (s.enabled_by is not None or any(a.source == "adaptive" for a in s.args))
                   for s in plan)  # fmt: skip
    if not switched:
        return [compose_plan(derivation, plan, False, zero, cached, f"{prefix}_fused_step", *extra)]
    return [compose_plan(derivation, plan, True, zero, cached, f"{prefix}_fused_adapting", *extra),
            compose_plan(derivation, plan, False, zero, cached, f"{prefix}_fused_plain", *extra)]  # fmt: skip


def switches(derivation: Derivation, plan: tuple, upper: str) -> list[str]:
    """C tests of every adaptation switch the plan reads, in plan order (each once)."""
    found: dict[str, None] = {}
    for step in plan:
        if not isinstance(step, Kernel):
            continue
        for ref in step.args:
            if ref.source == "adaptive":
                found[f"p->{ref.owner}.{ref.field}_adapt > {upper}_HALF"] = None
        if step.enabled_by is not None:
            found[f"p->{step.enabled_by.owner}.{step.enabled_by.field} > {upper}_HALF"] = None
    return list(found)


def fused_layout(layout: CLayout, derivation: Derivation, functions: list[FusedFunction], plan: tuple) -> CLayout:
    """``layout`` (the modular one, glue included) with its kernel calls replaced by the
    fused function(s); buffers the fused function folds as zeros are cleared only when the
    glue reads them."""
    tests = switches(derivation, plan, layout.upper)
    any_on = " || ".join(f"({t})" for t in tests)
    steps = []
    sz_arg = sz_res = sz_iw = sz_w = 0
    for fused in functions:
        f = fused.function
        args, dynamic = [], []
        for ref in fused.args:
            if ref.owner == "" and ref.field in PACKED.values():
                # the caller's sensors and references in place (set every tick: the step
                # copies neither into the state in this mode), the parameters bound once
                args.append({"params": "(const VDC_REAL *)p", "sensors": "(const VDC_REAL *)in",
                             "references": "(const VDC_REAL *)ref"}[ref.field])  # fmt: skip
                dynamic.append(ref.field != "params")
                continue
            args.append(_expr(ref, derivation))  # adaptive: the estimate or the nominal, by its switch
            dynamic.append(ref.source == "adaptive")
        if fused.adapting:
            condition, what = any_on, "every kernel of the plan, adaptation laws included (a switch is set)"
        elif len(functions) > 1:
            condition, what = f"!({any_on})", "every kernel of the plan with every adaptation group off"
        else:
            condition, what = None, "every kernel of the plan"
        results = tuple(_pointer(f"s->buffers.{r.owner}.{r.field}", r.size) for r in fused.results)
        steps.append(Call(f.name(), f"fused: {what}", tuple(args), results, condition, sz_arg, sz_res,
                          tuple(dynamic)))  # fmt: skip
        sz_arg += max(f.sz_arg(), 1)
        sz_res += max(f.sz_res(), 1)
        sz_iw, sz_w = max(sz_iw, f.sz_iw()), max(sz_w, f.sz_w())
    read = {f"s->buffers.{o}.{f}" for o, f in glue_reads(derivation)}
    return read_switches_once(dataclasses.replace(
        layout, steps=steps, sz_arg=sz_arg, sz_res=sz_res, sz_iw=sz_iw, sz_w=sz_w,
        zero_buffers=[z for z in layout.zero_buffers if z[0] in read]))  # fmt: skip


def manifest_section(functions: list[FusedFunction], prefix: str) -> dict:
    return {
        "emission": EMISSION,
        "fused_step": {
            "file": f"{prefix}_fused.c",
            "note": "the plan's kernels composed in plan order into one CasADi SX function (common "
            "subexpressions eliminated across kernels); the subsystems' kernels are not emitted as C",
            "functions": [
                {"name": f.function.name(), "runs_when": "any adaptation switch set" if f.adapting else
                 ("every adaptation switch clear" if len(functions) > 1 else "every tick"),
                 "composes": list(f.kernels), "operations": int(f.function.n_instructions()),
                 "reads": [f"{r.source}:{r.owner + '.' if r.owner else ''}{r.field}" for r in f.args],
                 "writes": [f"buffer:{r.owner}.{r.field}" for r in f.results]}
                for f in functions
            ],  # fmt: skip
        },
    }


def patch_manifest(text: str, extra: dict) -> dict:
    """The manifest dict with the fused mode's keys (``input_hash`` replaced in place)."""
    manifest = json.loads(text)
    manifest.update(extra)
    return manifest


def _packed_check(prefix: str, layout: CLayout) -> str:
    """Compile-time check that each packed struct is its VDC_REAL members and nothing else."""
    sizes = packed_sizes(layout)
    lines = [f"\n/* {prefix}_fused reads the parameters, sensors and references as arrays of VDC_REAL:\n"
             " * each struct must be its members, without padding (an array of -1 elements otherwise). */\n"
             f'#include "{prefix}.h"\n']  # fmt: skip
    for source, c_type in (("param", "params_t"), ("sensor", "sensors_t"), ("reference", "references_t")):
        if sizes[source]:
            lines.append(f"typedef char {prefix}_fused_packed_{c_type}[(sizeof({prefix}_{c_type}) == "
                         f"{sizes[source]} * sizeof(VDC_REAL)) ? 1 : -1];\n")  # fmt: skip
    return "".join(lines)


def _zero_keys(layout: CLayout) -> set[tuple[str, str]]:
    keys = set()
    for lvalue, _ in layout.zero_buffers:
        owner, field = lvalue[len("s->buffers."):].split(".", 1)
        keys.add((owner, field))
    return keys


def render_fused(derivation: Derivation):
    """The fused folder's files in memory (an ``emit.Emission``, as ``emit.render`` returns)."""
    prefix = derivation.prefix
    # sin/cos of (joint angle + mounting angle) by angle sums from the link's rotation and
    # a cache the glue keeps: CSE cannot find that identity itself (trigonometry.py)
    plan, _, caches = share_trigonometry(derivation.plan)
    modular = build_layout(dataclasses.replace(derivation, plan=plan), tuple(caches))
    cached = {(c.buffer.owner, c.buffer.field) for c in caches}
    functions = fused_functions(derivation, plan, _zero_keys(modular), cached, modular)
    layout = fused_layout(modular, derivation, functions, plan)
    layout.subsystem_files = [f"{prefix}_fused"]
    env = _environment()
    variant = derivation.sog.variant
    context = {
        "glue_copies_inputs": False,  # the fused function reads in and ref directly
        **layout.__dict__,
        "defaults": dict(layout.defaults),
        "version": __version__,
        "variant_file": _variant_file_label(derivation),
        "description": variant.description,
        "rate_hz": f"{variant.control.rate_hz:g}",
        "safe_bits_text": ", ".join(SAFE_BITS),
        "math_functions": MATH_FUNCTIONS,
        "outputs_first_actuator": next((o.c_name[2:] for o in layout.outputs if o.name.startswith("u.")), ""),
    }
    # the set-up tables (argument bindings, parameter checks) as the modular glue has them
    context.update(tables.template_context(layout.steps, layout.init_checks))
    files: dict[str, str] = {}
    base = f"{prefix}_fused"
    files[f"{base}.c"], files[f"{base}.h"] = generate_subsystem_source(
        base, [f.function for f in functions], f"{prefix}_config.h")
    files[f"{base}.c"] += _packed_check(prefix, modular)
    files[f"{prefix}_config.h"] = env.get_template("config.h.j2").render(context)
    files[f"{prefix}.h"] = env.get_template("controller.h.j2").render(context)
    files[f"{prefix}.c"] = env.get_template("controller.c.j2").render(context)
    files[f"{prefix}.py"] = env.get_template("wrapper.py.j2").render(context)
    files["sog.dot"] = to_dot(derivation.sog)
    files["sog.svg"] = to_svg(derivation.sog)
    files.update(rnea.bench_files(derivation, env, context))
    headers = {"fused": files[f"{base}.h"],
               "bench": "".join(text for name, text in files.items() if name.startswith("bench/") and ".h" in name)}
    check_generated_names(derivation, layout, headers, {f"{prefix}{end}" for end in (".h", ".c", ".py", "_config.h")},
                          {f"{base}.c": "fused", f"{base}.h": "fused"})  # fmt: skip
    kernel_files = {m.name: [f"{base}.c", f"{base}.h"] for m in derivation.subsystems}
    sources = sorted([f"{prefix}.c", f"{base}.c"])
    extra = manifest_section(functions, prefix)

    def patch(manifest: dict) -> dict:
        return {**manifest, "input_hash": fused_hash(manifest["input_hash"]), **extra}

    return Emission(derivation, layout, context, files, kernel_files, sources, {}, [], [], [], list(caches),
                    manifest_patch=patch)  # fmt: skip
