"""Assemble every file of ``generated/<variant>/`` in memory (pipeline stage 5).

Same input, same bytes: the CasADi version is pinned, floats are printed with repr, and
nothing depends on time, paths or dictionary order beyond the derivation's own order.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import jinja2

from vdc_compose import __version__, escaping
from vdc_compose.codegen import rnea, sizes, stack_usage, tables
from vdc_compose.codegen.folding import Folded, fold_plan
from vdc_compose.codegen.fusion import Fused, fuse_adaptation
from vdc_compose.codegen.kernels import MATH_FUNCTIONS, generate_subsystem_source
from vdc_compose.codegen.layout import INIT_CODES, SAFE_BITS, Call, CLayout, build_layout, parameter_requirements
from vdc_compose.codegen.names import check_generated_names
from vdc_compose.codegen.stack_usage import MAKEFILE_CFLAGS, StackReport
from vdc_compose.codegen.testbench import TestbenchFiles, TestbenchRequest
from vdc_compose.codegen.trigonometry import SharedTrig, TrigCache, share_trigonometry
from vdc_compose.derive import Derivation
from vdc_compose.package_data import templates_dir
from vdc_compose.sog.picture import to_dot, to_svg

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = templates_dir()


def _environment() -> jinja2.Environment:
    """The templates' environment with the escaping filters (vdc_compose/escaping.py): a
    template prints free text (a description, a file name) only through its target's filter."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters.update(escaping.FILTERS)
    return env


# Code that cannot change what compose writes (running, simulating, scenario files, the
# command line); a test bench's recording hashes sim/, runtime/ and scenario/ itself.
NOT_IN_FINGERPRINT = ("sim/", "runtime/", "scenario/", "cli.py", "__main__.py", "urdf_import.py")


def source_fingerprint() -> str:
    """Hash of the code and templates that turn a variant into files."""
    digest = hashlib.sha256()
    # labels as in the source tree, so that a wheel and a checkout hash alike
    for root, label, pattern in ((PACKAGE_ROOT, "vdc_compose", "**/*.py"), (TEMPLATES, "templates", "*.j2")):
        for path in sorted(root.glob(pattern)):
            if path.relative_to(root).as_posix().startswith(NOT_IN_FINGERPRINT):
                continue
            digest.update(f"{label}/{path.relative_to(root).as_posix()}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def source_fingerprint_of(*folders: str) -> str:
    """Hash of the package's code under ``folders`` (``sim/``): what a test bench recording runs."""
    digest = hashlib.sha256()
    for folder in folders:
        for path in sorted((PACKAGE_ROOT / folder).glob("**/*.py")):
            digest.update(path.relative_to(PACKAGE_ROOT).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def input_hash(derivation: Derivation, testbench: TestbenchRequest | None = None) -> str:
    """Hash of everything the output depends on: variant, tool versions (the gcc that
    measures the stack included), our sources, and the test bench asked for, if any."""
    canonical = json.dumps(derivation.sog.variant.model_dump(mode="json"), sort_keys=True)
    canonical += derivation.sog.variant.source.root_file.name if derivation.sog.variant.source else ""
    gcc = stack_usage.compiler()
    parts = [canonical, __version__, ca.__version__, source_fingerprint(),
             f"gcc {gcc.version} {gcc.target}" if gcc else "no gcc"]  # fmt: skip
    if testbench is not None:
        recording = source_fingerprint_of("sim", "runtime", "scenario")
        parts += [f"testbench {testbench.scenario} {testbench.ticks}", recording]
        if testbench.digest:
            parts.append(f"scenario file {testbench.digest}")
    digest = hashlib.sha256()
    for part in parts:
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()


def _variant_file_label(derivation: Derivation) -> str:
    source = derivation.sog.variant.source
    if source is None:
        return derivation.prefix
    return f"variants/{Path(source.root_file).name}"


@dataclass
class Emission:
    """Every file of the folder except the ones that need the proof, the stack report or a
    test bench (``proof.md``, ``manifest.json``, ``Makefile``), and what those need."""

    derivation: Derivation
    layout: CLayout
    context: dict
    files: dict[str, str]
    kernel_files: dict[str, list[str]]
    sources: list[str]  # the .c files of the controller, as compiled by the Makefile
    shared: dict[str, str]  # kernel -> the kernel whose identical code the step runs for it
    folded: list[Folded] = dataclasses.field(default_factory=list)  # in <prefix>_folded.c
    fused: list[Fused] = dataclasses.field(default_factory=list)  # in <prefix>_folded.c too (fusion.py)
    shared_trig: list[SharedTrig] = dataclasses.field(default_factory=list)  # and trigonometry.py's
    trig_caches: list[TrigCache] = dataclasses.field(default_factory=list)
    manifest_patch: object = None  # fused mode (fused_step.py): manifest dict -> manifest dict


def render(derivation: Derivation) -> Emission:
    """Render the C sources, wrapper, pictures and bench harness (pure, in memory)."""
    prefix = derivation.prefix
    plan, folded = fold_plan(derivation)
    plan, shared_trig, caches = share_trigonometry(plan)
    plan, fused = fuse_adaptation(plan)
    layout = build_layout(dataclasses.replace(derivation, plan=plan), tuple(caches))
    env = _environment()
    variant = derivation.sog.variant
    context = {
        **layout.__dict__,
        "defaults": dict(layout.defaults),
        "version": __version__,
        "variant_file": _variant_file_label(derivation),
        "description": variant.description,
        "rate_hz": f"{variant.control.rate_hz:g}",
        "safe_bits_text": ", ".join(SAFE_BITS),
        "math_functions": MATH_FUNCTIONS,
        "outputs_first_actuator": next(
            (o.c_name[2:] for o in layout.outputs if o.name.startswith("u.")), ""
        ),
    }
    files: dict[str, str] = {}
    kernel_files: dict[str, list[str]] = {}
    bodies: dict[str, str] = {}
    for model in derivation.subsystems:
        base = f"{prefix}_{model.name}"
        source, header = generate_subsystem_source(
            base, [k.function for k in model.kernels], f"{prefix}_config.h"
        )
        files[f"{base}.c"], files[f"{base}.h"] = source, header
        kernel_files[model.name] = [f"{base}.c", f"{base}.h"]
        bodies.update(kernel_bodies(source))
    own = [k.function.name() for m in derivation.subsystems for k in m.kernels]
    copies = [f.function.name() for f in (*shared_trig, *fused)]
    if folded or fused or shared_trig:  # the glue's own file: kernels specialised to their place in the plan
        base = f"{prefix}_folded"
        functions = [f.function for f in (*folded, *shared_trig, *fused)]
        source, header = generate_subsystem_source(base, functions, f"{prefix}_config.h")
        bodies.update(kernel_bodies(source))
        # fused and shared-trig copies of one kind are identical too (never the folded ones:
        # those are one of a kind); the step runs the first, so the file holds only that one
        repeated = set(shared_code(bodies, own + copies)) & set(copies)
        if repeated:
            functions = [f for f in functions if f.name() not in repeated]
            source, header = generate_subsystem_source(base, functions, f"{prefix}_config.h")
        files[f"{base}.c"], files[f"{base}.h"] = source, header
        layout.subsystem_files.append(base)
    shared = shared_code(bodies, own + copies)
    layout.steps = [_run_shared(step, shared, prefix) for step in layout.steps]
    context["steps"] = layout.steps
    context.update(tables.template_context(layout.steps, layout.init_checks))
    files[f"{prefix}_config.h"] = env.get_template("config.h.j2").render(context)
    files[f"{prefix}.h"] = env.get_template("controller.h.j2").render(context)
    files[f"{prefix}.c"] = env.get_template("controller.c.j2").render(context)
    sources = sorted([f"{prefix}.c", *(f"{prefix}_{m.name}.c" for m in derivation.subsystems),
                      *([f"{prefix}_folded.c"] if folded or fused or shared_trig else [])])  # fmt: skip
    files[f"{prefix}.py"] = env.get_template("wrapper.py.j2").render(context)
    files["sog.dot"] = to_dot(derivation.sog)
    files["sog.svg"] = to_svg(derivation.sog)
    files.update(rnea.bench_files(derivation, env, context))
    headers = {model.name: files[f"{prefix}_{model.name}.h"] for model in derivation.subsystems}
    if folded or fused or shared_trig:
        headers["folded"] = files[f"{prefix}_folded.h"]
    headers["bench"] = "".join(text for name, text in files.items() if name.startswith("bench/") and ".h" in name)
    check_generated_names(derivation, layout, headers, {f"{prefix}{end}" for end in (".h", ".c", ".py", "_config.h")},
                          {file: name for name, owned in kernel_files.items() for file in owned})  # fmt: skip
    return Emission(derivation, layout, context, files, kernel_files, sources, shared, folded, fused,
                    shared_trig, caches)


# A public kernel of CasADi's file: ``int NAME(...){ (void)...; return casadi_fK(...); }``,
# and the static function ``casadi_fK`` that computes it.
_PUBLIC_KERNEL = re.compile(r"^int (\w+)\(const casadi_real\*\* arg, [^)]*\)\{\n(?:  \(void\)\w+;\n)*"
                            r"  return (casadi_f\d+)\(arg, res, iw, w, mem\);\n\}", re.M)  # fmt: skip
_STATIC_KERNEL = re.compile(r"^static int (casadi_f\d+)\(const casadi_real\*\* arg, .*?^\}\n", re.S | re.M)


# Names a kernel body may use and still mean the same in every file: CasADi's types and
# its small math helpers, whose definitions are the same text in every file.
_CASADI_NAME = re.compile(r"\bcasadi_\w+")
_GENERIC_NAMES = {"casadi_real", "casadi_int", "casadi_f", "casadi_fmax", "casadi_fmin", "casadi_sq",
                  "casadi_fabs", "casadi_sign"}  # fmt: skip


def kernel_bodies(source: str) -> dict[str, str]:
    """Kernel name -> the C text that computes it, with its file-local name neutralised."""
    statics = {m.group(1): m.group(0).replace(m.group(1), "casadi_f", 1) for m in _STATIC_KERNEL.finditer(source)}
    found = {m.group(1): statics[m.group(2)] for m in _PUBLIC_KERNEL.finditer(source)}
    if not found or len(found) != len(statics):
        raise RuntimeError("unexpected CasADi code layout (kernel wrappers); check the pinned CasADi version")
    return found


def shared_code(bodies: dict[str, str], order: list[str]) -> dict[str, str]:
    """Kernel name -> the earlier kernel (in plan order) whose C text is identical, if any.

    Links and actuators of one kind compute the same expression graph from different
    buffers and parameters (the parameters are run-time data), so their kernels' C text
    is the same. The step then runs one copy of that code for all of them: one copy in
    the instruction cache instead of N (issue 6: N = 24 links). Every subsystem's file
    still has its own complete, self-contained kernels (modularity is kept); the
    comparison of the step with the plan run in CasADi (tests/test_step_matches_plan.py)
    checks the sharing.
    """
    first: dict[str, str] = {}
    shared = {}
    for name in order:
        body = bodies[name]
        if not set(_CASADI_NAME.findall(body)) <= _GENERIC_NAMES:
            continue  # it reads file-local data (a constant table, another function): never shared
        if body in first:
            shared[name] = first[body]
        else:
            first[body] = name
    return shared


def _run_shared(step, shared: dict[str, str], prefix: str):
    if not isinstance(step, Call) or step.function not in shared:
        return step
    canonical = shared[step.function]
    comment = f"{step.comment}, running {canonical[len(prefix) + 1:]}'s code (identical C)"
    return dataclasses.replace(step, function=canonical, comment=comment)


def finish(
    emission: Emission, proof_markdown: str, stack: StackReport, testbench: TestbenchFiles | None = None
) -> dict[str, bytes]:
    """All files of the folder, keyed by path relative to it, as bytes."""
    files = dict(emission.files)
    # Only identifiers reach the Makefile; makefile_text refuses anything make would expand.
    makefile = {**emission.context, "prefix": escaping.makefile_text(emission.context["prefix"]),
                "sources": [escaping.makefile_text(s) for s in emission.sources],
                "cflags": " ".join(MAKEFILE_CFLAGS), "testbench": testbench}  # fmt: skip
    files["Makefile"] = _environment().get_template("Makefile.j2").render(makefile)
    cmake = {**makefile, "warning_flags": [f for f in MAKEFILE_CFLAGS if f.startswith(("-W", "-pedantic"))]}
    files["CMakeLists.txt"] = _environment().get_template("CMakeLists.txt.j2").render(cmake)
    files["proof.md"] = proof_markdown
    if testbench is not None:
        files.update(testbench.files)
    files["manifest.json"] = _manifest(emission, stack, testbench)
    return {name: text.encode("utf-8") for name, text in files.items()}


def emit(derivation: Derivation, proof_markdown: str) -> dict[str, bytes]:
    """All files of the generated folder, keyed by path relative to it; ``proof_markdown``
    is the rendered certificate (prove.render_certificate). Measures the stack usage here;
    the pipeline overlaps that measurement with the proof instead."""
    emission = render(derivation)
    return finish(emission, proof_markdown, stack_usage.measure(emission.files, emission.sources))


def _manifest(emission: Emission, stack: StackReport, testbench: TestbenchFiles | None) -> str:
    derivation, layout, kernel_files = emission.derivation, emission.layout, emission.kernel_files
    variant = derivation.sog.variant

    def signals(items, kind):
        return [
            {"name": s.name, "unit": s.unit, "kind": kind, "c_field": s.c_name,
             "description": s.description, **({"range": list(s.range)} if s.range else {})}
            for s in items
        ]  # fmt: skip

    manifest = {
        "variant": variant.name,
        "description": variant.description,
        "prefix": derivation.prefix,
        "input_hash": input_hash(derivation, testbench.request if testbench else None),
        "tools": {
            "vdc_compose": __version__,
            "casadi": ca.__version__,
            "gcc": stack.compiler.version if stack.compiler else None,
        },
        "sample_time_s": derivation.sample_time,
        "header": f"{derivation.prefix}.h",
        "sources": emission.sources,
        "real_type_macro": "VDC_REAL",
        "inputs": signals(layout.sensors, "sensor") + signals(layout.references, "reference"),
        "outputs": signals(layout.outputs, "output")
        + [{"name": "status", "unit": "bits", "kind": "status", "c_field": "status",
            "description": "status word, 0 = all well"}],  # fmt: skip
        "status_bits": [
            {"name": name.lower(), "bit": bit, "safe_state": name.lower() in SAFE_BITS,
             "description": text}
            for name, bit, text in layout.status_bits
        ],  # fmt: skip
        "parameters": [
            {"name": f"{m.name}.{p.name}", "subsystem": m.name, "field": p.name, "size": p.size,
             "unit": p.unit, "default": list(p.default), "description": p.description,
             "positive": p.positive, **parameter_requirements(m)[p.name]}
            for m in derivation.subsystems for p in m.params
        ],  # fmt: skip
        "init_codes": [{"code": -1, "name": "null_pointer", "description": "params or state is NULL"}]
        + [{"code": code, "name": name, "requirement": requirement, "description": text}
           for code, (name, requirement, text) in enumerate(INIT_CODES, start=1)],  # fmt: skip
        "subsystems": [
            {"name": m.name, "kind": m.kind,
             "kernels": [k.function.name() for k in m.kernels],
             "kernel_files": kernel_files[m.name],
             "step_runs_code_of": {k.function.name(): emission.shared[k.function.name()]
                                   for k in m.kernels if k.function.name() in emission.shared}}
            for m in derivation.subsystems
        ],  # fmt: skip
        "folded_kernels": [
            {"name": f.function.name(), "specialises": f.generic, "constant_arguments": f.constants,
             "file": f"{derivation.prefix}_folded.c"}
            for f in emission.folded
        ],  # fmt: skip
        "shared_trig_kernels": [
            {"name": f.function.name(), "specialises": f.generic, "reads_joint_trig_from": f.joint_trig,
             "file": _folded_file(emission, f.function.name()),
             "step_runs_code_of": emission.shared.get(f.function.name())}
            for f in emission.shared_trig
        ],  # fmt: skip
        "parameter_trig_caches": [
            {"buffer": f"{c.buffer.owner}.{c.buffer.field}", "parameter": f"{c.parameter.owner}.{c.parameter.field}",
             "holds": ["value", "sin", "cos"]}
            for c in emission.trig_caches
        ],  # fmt: skip
        "fused_kernels": [
            {"name": f.function.name(), "fuses": list(f.kernels), "file": _folded_file(emission, f.function.name()),
             "step_runs_code_of": emission.shared.get(f.function.name())}
            for f in emission.fused
        ],  # fmt: skip
        "sog": {
            "root": derivation.sog.root,
            "nodes": [{"name": n.name, "kind": n.kind} for n in derivation.sog.nodes],
            "cuts": [
                {"name": c.name, "kind": c.kind, "driving": c.driving, "driven": c.driven,
                 "frame": c.frame}
                for c in derivation.sog.cuts
            ],
        },  # fmt: skip
        "notes": {
            "required_velocity_derivative": "analytic (CasADi jtimes along measured joint "
            "velocities and required joint accelerations)",
            "required_force_derivative": f"filtered numerical derivative, first order, "
            f"{variant.control.force_derivative_filter_hz:g} Hz",
        },
        "work_sizes": {"sz_arg": layout.sz_arg, "sz_res": layout.sz_res, "sz_iw": layout.sz_iw,
                       "sz_w": layout.sz_w},  # fmt: skip
        "sizes_bytes": {
            "abi": sizes.abi(),
            "note": "struct sizes of one instance; the CasADi work arrays (arg, res, iw, w) are members "
            "of the state struct: arg and res hold every kernel call's pointer table, iw and w are sized "
            "by the largest kernel (work_sizes)",
            "double": sizes.struct_sizes(layout, "double"),
            "float": sizes.struct_sizes(layout, "float"),
        },
        "stack_usage": _stack_section(stack, derivation.prefix),
    }
    if emission.manifest_patch is not None:
        manifest = emission.manifest_patch(manifest)
    if testbench is not None:
        manifest["testbench"] = testbench.manifest
    return _dump(manifest)


def _folded_file(emission: Emission, name: str) -> str | None:
    """The file of a copy in ``<prefix>_folded.c``; None for one whose identical code the step
    runs under another name (``step_runs_code_of``): that one is not written twice."""
    return None if name in emission.shared else f"{emission.derivation.prefix}_folded.c"


# Per-function stack entries are many (one per CasADi helper): one line each keeps the
# manifest readable; everything else is printed by json.dumps as before.
_ONE_LINE = re.compile(r'"@one-line:(\d+)@"')


def _dump(manifest: dict) -> str:
    functions = manifest["stack_usage"].get("functions", [])
    if functions:
        manifest = {**manifest, "stack_usage": {**manifest["stack_usage"],
                    "functions": [f"@one-line:{i}@" for i in range(len(functions))]}}  # fmt: skip
    text = json.dumps(manifest, indent=2)
    if functions:
        text = _ONE_LINE.sub(lambda m: json.dumps(functions[int(m.group(1))]), text)
    return text + "\n"


def _stack_section(stack: StackReport, prefix: str) -> dict:
    if stack.compiler is None:
        return {"note": stack_usage.NO_COMPILER}
    entries = {}
    for name in (f"{prefix}_step", f"{prefix}_init"):
        entry = stack.entry_point(name)
        entries[name] = {
            "frame_bytes": entry.frame_bytes,
            "worst_case_bytes": entry.worst_case_bytes,
            "bounded": entry.bounded,
            "deepest_chain": list(entry.deepest_chain),
            "external_calls_not_counted": list(entry.external_calls),
        }
    return {
        "method": stack_usage.METHOD,
        "compiler": f"gcc {stack.compiler.version}",
        "target": stack.compiler.target,
        "flags": stack.flags,
        "entry_points": entries,
        "functions": [{"file": f.file, "function": f.function, "bytes": f.bytes, "qualifier": f.qualifier}
                      for f in stack.functions],  # fmt: skip
    }
