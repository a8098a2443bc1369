"""Contract of the generated C sources: what a PLC integrator relies on.

* every source in ``manifest["sources"]`` compiles cleanly under strict C99 (gcc, and clang
  when installed), in double and in single precision, unoptimised and at -O2;
* the objects import nothing but libm (and the compiler's stack-protector hook): no heap,
  no stdio, no exit/abort; any new import fails the allow-list so it gets a review;
* the objects hold no writable global or static data (only text and read-only data), and
  every exported symbol carries the controller's prefix;
* one instance is fully described by its (params, state) pair: two instances stepped
  alternately give bit-identical outputs to each stepped alone, from C and from Python.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
REALS = ("double", "float")
OPT_LEVELS = ("-O0", "-O2")
COMPILERS = ("gcc", "clang")

# Imports that must never appear: heap, stdio, process termination.
FORBIDDEN_IMPORTS = frozenset(
    {
        "malloc",
        "calloc",
        "realloc",
        "free",
        "printf",
        "fprintf",
        "puts",
        "fopen",
        "fwrite",
        "fread",
        "exit",
        "abort",
    }
)

# libm functions a generated kernel may legitimately call (C99 <math.h>, double and float
# flavours) plus GNU sincos/sincosf, which gcc -O2 forms from a sin and a cos of one angle.
_LIBM_DOUBLE = (
    "sqrt",
    "cbrt",
    "hypot",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "atan2",
    "sinh",
    "cosh",
    "tanh",
    "asinh",
    "acosh",
    "atanh",
    "exp",
    "exp2",
    "expm1",
    "log",
    "log2",
    "log10",
    "log1p",
    "pow",
    "fabs",
    "fmax",
    "fmin",
    "fmod",
    "floor",
    "ceil",
    "round",
    "trunc",
    "copysign",
    "erf",
    "erfc",
    "sincos",
)
LIBM_ALLOWED = frozenset(_LIBM_DOUBLE) | frozenset(f + "f" for f in _LIBM_DOUBLE)

# What gcc/clang insert for -fstack-protector* (glibc, musl, bare-metal newlib variants).
STACK_PROTECTOR_ALLOWED = frozenset({"__stack_chk_fail", "__stack_chk_fail_local", "__stack_chk_guard"})

# The four functions gcc and clang may call on their own, even in freestanding code (GCC manual,
# "Standards": a freestanding environment must provide memcpy, memmove, memset and memcmp);
# clang -O2 turns the glue's zeroing loops into memset. Every C runtime and PLC toolchain has them.
COMPILER_IMPLIED_ALLOWED = frozenset({"memcpy", "memmove", "memset", "memcmp"})

ALLOWED_IMPORTS = LIBM_ALLOWED | STACK_PROTECTOR_ALLOWED | COMPILER_IMPLIED_ALLOWED

# nm symbol types that are acceptable in a controller object: code and read-only data
# (global or local), and undefined references (checked separately against the allow-list).
READ_ONLY_SYMBOL_TYPES = frozenset("TtRr")
WRITABLE_SYMBOL_TYPES = {
    "D": "initialised data (.data)",
    "d": "initialised data (.data)",
    "B": "zero-initialised data (.bss)",
    "b": "zero-initialised data (.bss)",
    "C": "common (tentative definition)",
    "G": "small initialised data",
    "g": "small initialised data",
    "S": "small zero-initialised data",
    "s": "small zero-initialised data",
    "V": "weak object",
    "v": "weak object",
    "u": "unique global",
}
WRITABLE_SECTION_PREFIXES = (".data", ".bss", ".sdata", ".sbss", "COMMON", ".tdata", ".tbss")
# Constant data that holds addresses (clang's pointer tables for the kernels' switch statements,
# under PIE): relocated at load time, then read-only (RELRO); on a PLC link it goes with .rodata.
READ_ONLY_AFTER_RELOCATION_PREFIXES = (".data.rel.ro",)


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------
def _manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def _require_tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} not found on PATH: this leg of the C contract was not checked")
    return path


def _nm(obj: Path, *flags: str) -> list[tuple[str, str]]:
    """``nm -P`` of one object as (name, type) pairs."""
    result = subprocess.run([_require_tool("nm"), "-P", *flags, str(obj)], capture_output=True, text=True)
    assert result.returncode == 0, f"nm {' '.join(flags)} {obj.name} failed: {result.stderr}"
    pairs = []
    for line in result.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and not line.rstrip().endswith(":"):
            pairs.append((parts[0], parts[1]))
    return pairs


def undefined_symbols(obj: Path) -> set[str]:
    return {name for name, kind in _nm(obj, "-u") if kind in ("U", "w", "v")}


def disallowed_symbol_types(obj: Path) -> list[str]:
    """Symbols of ``obj`` that are neither code, read-only data nor undefined."""
    bad = []
    for name, kind in _nm(obj):
        if kind in READ_ONLY_SYMBOL_TYPES or kind == "U":
            continue
        what = WRITABLE_SYMBOL_TYPES.get(kind, "not text or read-only data")
        bad.append(f"{obj.name}: {name} (nm type '{kind}': {what})")
    return bad


def writable_sections(obj: Path) -> list[str]:
    """Non-empty writable data sections of ``obj`` (catches data that carries no symbol)."""
    result = subprocess.run([_require_tool("size"), "-A", str(obj)], capture_output=True, text=True)
    assert result.returncode == 0, f"size -A {obj.name} failed: {result.stderr}"
    bad = []
    for line in result.stdout.splitlines():
        parts = line.split()
        if parts and parts[0].startswith(READ_ONLY_AFTER_RELOCATION_PREFIXES):
            continue
        if len(parts) >= 2 and parts[0].startswith(WRITABLE_SECTION_PREFIXES) and parts[1].isdigit():
            if int(parts[1]) > 0:
                bad.append(f"{obj.name}: section {parts[0]} has {parts[1]} bytes")
    return bad


def classify_imports(objects: list[Path]) -> tuple[set[str], set[str], set[str]]:
    """(forbidden, unexpected, external) undefined symbols of a set of objects.

    References between the objects themselves (the step calling the kernels) are
    resolved first; what is left is what the controller imports from the platform.
    """
    defined: set[str] = set()
    undefined: set[str] = set()
    for obj in objects:
        defined |= {name for name, kind in _nm(obj, "--defined-only") if kind.isupper()}
        undefined |= undefined_symbols(obj)
    external = undefined - defined
    forbidden = external & FORBIDDEN_IMPORTS
    unexpected = external - ALLOWED_IMPORTS - forbidden
    return forbidden, unexpected, external


@dataclass
class Build:
    objects: list[Path] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)


def _compile_one(cc: str, folder: Path, source: str, out: Path, real: str, opt: str) -> str | None:
    cmd = [cc, opt, *STRICT_FLAGS, f"-DVDC_REAL={real}", "-I", str(folder), "-c",
           str(folder / source), "-o", str(out)]  # fmt: skip
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        return f"$ {' '.join(cmd)}\n{result.stderr.strip()}"
    return None


@pytest.fixture(scope="module")
def strict_build(arm_generated, tmp_path_factory):
    """``strict_build(compiler, real, opt)`` -> Build; each combination compiled once."""
    sources = _manifest(arm_generated)["sources"]
    cache: dict[tuple[str, str, str], Build] = {}

    def build(compiler: str, real: str, opt: str) -> Build:
        key = (compiler, real, opt)
        if key in cache:
            return cache[key]
        cc = _require_tool(compiler)
        out_dir = tmp_path_factory.mktemp(f"obj-{compiler}-{real}{opt}")
        outs = [out_dir / (Path(s).stem + ".o") for s in sources]
        with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
            errors = list(pool.map(lambda so: _compile_one(cc, arm_generated, so[0], so[1], real, opt),
                                   zip(sources, outs)))  # fmt: skip
        cache[key] = Build(objects=outs, failures=[e for e in errors if e])
        return cache[key]

    return build


def _objects_or_fail(strict_build, compiler: str, real: str, opt: str) -> list[Path]:
    build = strict_build(compiler, real, opt)
    if build.failures:
        pytest.fail(f"strict {compiler} compile failed (see test_strict_compile):\n" + "\n".join(build.failures))
    return build.objects


opts = pytest.mark.parametrize("opt", OPT_LEVELS)
reals = pytest.mark.parametrize("real", REALS)
compilers = pytest.mark.parametrize("compiler", COMPILERS)


# ---------------------------------------------------------------------------------------
# 1. strict compile
# ---------------------------------------------------------------------------------------
def test_manifest_sources_are_the_plc_sources(arm_generated):
    manifest = _manifest(arm_generated)
    sources = manifest["sources"]
    assert sources, "manifest lists no C sources"
    assert all((arm_generated / s).is_file() for s in sources)
    assert not any(s.startswith("bench") for s in sources), "bench/ is not part of the PLC sources"
    kernel_files = {f for sub in manifest["subsystems"] for f in sub["kernel_files"] if f.endswith(".c")}
    assert kernel_files <= set(sources), f"kernel sources missing from manifest: {kernel_files - set(sources)}"


@compilers
@reals
@opts
def test_strict_compile(strict_build, compiler, real, opt):
    build = strict_build(compiler, real, opt)
    assert not build.failures, "\n\n".join(build.failures)
    assert all(o.is_file() for o in build.objects)


# ---------------------------------------------------------------------------------------
# 2. imports: libm and stack protection only
# ---------------------------------------------------------------------------------------
@compilers
@reals
@opts
def test_objects_import_only_libm(strict_build, compiler, real, opt):
    objects = _objects_or_fail(strict_build, compiler, real, opt)
    forbidden, unexpected, external = classify_imports(objects)
    assert not forbidden, f"forbidden imports (heap/stdio/exit): {sorted(forbidden)}"
    assert not unexpected, (
        f"imports outside the libm/stack-protector allow-list: {sorted(unexpected)}; "
        "review the new dependency and extend ALLOWED_IMPORTS only if it is fine on a PLC"
    )
    assert external, "no libm import at all: the nm parsing is probably broken"


@compilers
@opts
def test_exported_symbols_carry_the_prefix(arm_generated, strict_build, compiler, opt):
    """Two different controllers must link into one PLC program without clashes."""
    prefix = _manifest(arm_generated)["prefix"] + "_"
    objects = _objects_or_fail(strict_build, compiler, "double", opt)
    stray = sorted({f"{o.name}: {name}" for o in objects for name, kind in _nm(o, "--defined-only")
                    if kind.isupper() and not name.startswith(prefix)})  # fmt: skip
    assert not stray, f"exported symbols without the '{prefix}' prefix: {stray}"


# ---------------------------------------------------------------------------------------
# 3. no mutable global state
# ---------------------------------------------------------------------------------------
@compilers
@reals
@opts
def test_no_writable_global_or_static_data(strict_build, compiler, real, opt):
    objects = _objects_or_fail(strict_build, compiler, real, opt)
    bad = [b for o in objects for b in disallowed_symbol_types(o)]
    bad += [b for o in objects for b in writable_sections(o)]
    assert not bad, "writable global/static data in the controller objects:\n" + "\n".join(bad)


def test_default_params_are_read_only(arm_generated, strict_build):
    prefix = _manifest(arm_generated)["prefix"]
    objects = _objects_or_fail(strict_build, "gcc", "double", "-O0")
    kinds = {kind for o in objects for name, kind in _nm(o, "--defined-only") if name == f"{prefix}_default_params"}
    assert kinds == {"R"}, f"{prefix}_default_params should be exported const data (nm 'R'), got {kinds}"


def test_the_checkers_catch_violations(tmp_path):
    """The nm-based checks above are not vacuous: a bad object trips every one of them."""
    cc = _require_tool("gcc")
    src = tmp_path / "bad.c"
    src.write_text(
        "#include <stdio.h>\n#include <stdlib.h>\n#include <math.h>\n"
        "int counter;\nstatic double history[4] = {1.0, 2.0, 3.0, 4.0};\nconst double table[2] = {1.0, 2.0};\n"
        "double bad_step(double x) {\n  static int calls;\n  char *p = malloc(16);\n"
        "  ++calls; ++counter; history[calls & 3] = x;\n  if (p == 0) abort();\n"
        '  printf("%d\\n", calls); free(p);\n  return sqrt(x) + table[1] + history[0] + (getenv("VDC") != 0);\n}\n'
    )
    obj = tmp_path / "bad.o"
    subprocess.run([cc, "-O0", "-c", str(src), "-o", str(obj)], check=True, capture_output=True)
    forbidden, unexpected, external = classify_imports([obj])
    assert {"malloc", "free", "abort"} <= forbidden
    assert "printf" in forbidden
    assert unexpected == {"getenv"}, unexpected  # a new, unlisted dependency is reported
    assert "sqrt" in external and "sqrt" not in forbidden | unexpected
    bad = "\n".join(disallowed_symbol_types(obj))
    assert "counter" in bad and "history" in bad and "calls" in bad, bad
    assert "table" not in bad, bad
    assert writable_sections(obj)


# ---------------------------------------------------------------------------------------
# 4. two instances in C: interleaved == alone, bit for bit
# ---------------------------------------------------------------------------------------
# Operating point near the nominal configuration of the flagship arm (rad).
NOMINAL_Q = {"slew": 0.1, "lift": 0.3, "tilt": -1.0}
# Scenario bits, shared by the C driver (argv[1]) and the Python test.
ADAPT = 1  # every ``*_adapt`` switch on, so the adapted estimates live in the state
LINEAR_VALVES = 2  # valve coefficients and their bounds x VALVE_SCALE: commands stay inside (-1, 1)
VALVE_SCALE = 1000.0
SCENARIOS = {"nominal": 0, "adapting": ADAPT, "adapting_linear_valves": ADAPT | LINEAR_VALVES}
# With the default valves this input profile has some valve command clamped to +-1 on every
# tick (status "saturated"); clamping can hide a coupling that reaches only the valve command
# (e.g. through the required-force derivative filter). The linear-valve scenario keeps every
# command inside (-1, 1), status 0 throughout, so that path is compared unclamped.
Q_AMPLITUDE = 0.05  # rad, sensed position excursion around the operating point
B_Q_D_OFFSET = 0.02  # rad, instance B's desired positions are offset by this much
N_TICKS = 500


@dataclass(frozen=True)
class Wave:
    """``bias + amp * sin(w t + phase)`` with its first two time derivatives."""

    bias: float
    amp: float
    w: float
    phase: float

    def c(self, t: str = "t", order: int = 0) -> str:
        f = ("sin", "cos", "sin")[order]
        gain = (self.amp, self.amp * self.w, -self.amp * self.w * self.w)[order]
        bias = self.bias if order == 0 else 0.0
        return f"({bias!r} + {gain!r} * {f}({self.w!r} * {t} + {self.phase!r}))"

    def py(self, t: float, order: int = 0) -> float:
        f = (math.sin, math.cos, math.sin)[order]
        gain = (self.amp, self.amp * self.w, -self.amp * self.w * self.w)[order]
        bias = self.bias if order == 0 else 0.0
        return bias + gain * f(self.w * t + self.phase)


def input_plan(manifest: dict, variant) -> dict[str, tuple[Wave, int, float]]:
    """For every manifest input: (wave, derivative order, offset of instance B).

    Positions stay inside the joint limits of the variant, chamber pressures in
    [1, 19] MPa, supply/tank at the variant's values. Unknown signal names fail loudly
    so that a new input kind gets a deliberate rule instead of a silent zero.
    """
    limits = {link.joint.name: link.joint.limits for link in variant.links if link.joint is not None}
    centre = {}
    for joint, lim in limits.items():
        c = NOMINAL_Q.get(joint, 0.5 * (lim.lower + lim.upper))
        assert lim.lower < c - 2 * Q_AMPLITUDE - B_Q_D_OFFSET and c + 2 * Q_AMPLITUDE + B_Q_D_OFFSET < lim.upper, (
            f"operating point of joint {joint} is not well inside its limits {lim}")  # fmt: skip
        centre[joint] = c
    plan: dict[str, tuple[Wave, int, float]] = {}
    for i, sig in enumerate(manifest["inputs"]):
        name = sig["name"]
        w = 2 * math.pi * (0.7 + 0.37 * i)  # rad/s, distinct per signal
        phase = 0.61 * i
        head, _, tail = name.partition(".")
        if head in ("q", "dq") and tail in centre:
            wave = Wave(centre[tail], Q_AMPLITUDE, 2 * math.pi * 0.9, 0.4 * len(tail))
            plan[name] = (wave, 0 if head == "q" else 1, 0.0)
        elif head in ("q_d", "dq_d", "ddq_d") and tail in centre:
            wave = Wave(centre[tail], 0.5 * Q_AMPLITUDE, 2 * math.pi * 0.6, 0.3 * len(tail))
            order = ("q_d", "dq_d", "ddq_d").index(head)
            plan[name] = (wave, order, B_Q_D_OFFSET if order == 0 else 0.0)
        elif head in ("p_a", "p_b") and tail:
            plan[name] = (Wave(10.0e6, 9.0e6, w, phase), 0, 0.0)  # [1, 19] MPa
        elif name == "p_s":
            plan[name] = (Wave(variant.hydraulics.supply_pressure, 0.0, 0.0, 0.0), 0, 0.0)
        elif name == "p_t":
            plan[name] = (Wave(variant.hydraulics.tank_pressure, 0.0, 0.0, 0.0), 0, 0.0)
        else:
            pytest.fail(f"no input rule for manifest input '{name}' ({sig['kind']}): extend input_plan")
    return plan


def adaptation_fields(manifest: dict) -> list[tuple[str, str]]:
    return [(p["subsystem"], p["field"]) for p in manifest["parameters"]
            if p["field"].endswith("_adapt") and p["size"] == 1]  # fmt: skip


VALVE_FIELDS = ("valve_coefficients", "valve_coefficients_lower", "valve_coefficients_upper")


def valve_fields(manifest: dict) -> list[tuple[str, str, int]]:
    return [(p["subsystem"], p["field"], p["size"]) for p in manifest["parameters"]
            if p["field"] in VALVE_FIELDS]  # fmt: skip


def configure(controller, manifest: dict, mode: int) -> None:
    """Python twin of the driver's ``setup``: apply the scenario bits to ``controller``."""
    if mode & ADAPT:
        for sub, fld in adaptation_fields(manifest):
            controller.set_param(f"{sub}.{fld}", 1.0)
    if mode & LINEAR_VALVES:
        for sub, fld, _ in valve_fields(manifest):
            name = f"{sub}.{fld}"
            controller.set_param(name, controller.get_param(name) * VALVE_SCALE)


def render_two_instances_driver(manifest: dict, variant) -> str:
    prefix = manifest["prefix"]
    plan = input_plan(manifest, variant)
    ts = float(manifest["sample_time_s"])
    safe_mask = sum(1 << b["bit"] for b in manifest["status_bits"] if b["safe_state"])
    fill = []
    for sig in manifest["inputs"]:
        wave, order, b_offset = plan[sig["name"]]
        target = "s" if sig["kind"] == "sensor" else "r"
        offset = f" + (inst ? {b_offset!r} : 0.0)" if b_offset else ""
        fill.append(f"  {target}->{sig['c_field']} = (VDC_REAL)({wave.c('t', order)}{offset});")
    adapt = [f"    p->{sub}.{fld} = 1;" for sub, fld in adaptation_fields(manifest)]
    valves = [f"    for (i = 0; i < {n}; ++i) p->{sub}.{fld}[i] *= (VDC_REAL){VALVE_SCALE!r};"
              for sub, fld, n in valve_fields(manifest)]  # fmt: skip
    assert adapt and valves, "manifest has no adaptation switches or valve coefficients"
    out_fields = [o["c_field"] for o in manifest["outputs"] if o["kind"] != "status"]
    diff = [f'    if (memcmp(&x->{f}, &y->{f}, sizeof x->{f}) != 0) '
            f'printf("  %s: %.17g vs %.17g\\n", "{f}", (double)x->{f}, (double)y->{f});'
            for f in out_fields]  # fmt: skip
    diff.append(
        '    if (x->status != y->status) printf("  status: %lu vs %lu\\n", '
        "(unsigned long)x->status, (unsigned long)y->status);"
    )
    nl = "\n"
    return f"""/* Two instances of {prefix} stepped interleaved vs alone; rendered by test_c_contract.py. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "{manifest["header"]}"

#define N_TICKS {N_TICKS}
#define SAFE_MASK {safe_mask}u

typedef {prefix}_params_t params_t;
typedef {prefix}_state_t state_t;
typedef {prefix}_sensors_t sensors_t;
typedef {prefix}_references_t references_t;
typedef {prefix}_outputs_t outputs_t;

static outputs_t out_a_inter[N_TICKS], out_b_inter[N_TICKS], out_a_alone[N_TICKS], out_b_alone[N_TICKS];

static void fill(int inst, int k, sensors_t *s, references_t *r) {{
  const double t = {ts!r} * (double)k;
  memset(s, 0, sizeof *s);
  memset(r, 0, sizeof *r);
{nl.join(fill)}
}}

static void setup(params_t *p, int mode) {{
  int i;
  *p = {prefix}_default_params;
  if (mode & {ADAPT}) {{
{nl.join(adapt)}
  }}
  if (mode & {LINEAR_VALVES}) {{
{nl.join(valves)}
  }}
  (void)i;
}}

static void step(state_t *st, const params_t *p, int inst, int k, outputs_t *out) {{
  sensors_t s;
  references_t r;
  fill(inst, k, &s, &r);
  memset(out, 0, sizeof *out); /* padding too, so memcmp compares values only */
  {prefix}_step(st, p, &s, &r, out);
}}

static void explain(const char *what, const outputs_t *x, const outputs_t *y) {{
  int k;
  for (k = 0; k < N_TICKS; ++k) {{
    if (memcmp(&x[k], &y[k], sizeof x[k]) != 0) break;
  }}
  printf("MISMATCH %s: first differing tick %d\\n", what, k);
  if (k < N_TICKS) {{
    x += k;
    y += k;
{nl.join(diff)}
  }}
}}

static int count_differing(const outputs_t *x, const outputs_t *y) {{
  int k, n = 0;
  for (k = 0; k < N_TICKS; ++k) n += memcmp(&x[k], &y[k], sizeof x[k]) != 0;
  return n;
}}

int main(int argc, char **argv) {{
  static params_t pa, pb;
  static state_t sa, sb;
  int k, rc = 0, safe_a = 0, safe_b = 0, changed_a = 0, flagged = 0;
  const int mode = argc > 1 ? atoi(argv[1]) : 0;

  setup(&pa, mode);
  setup(&pb, mode);
  if ({prefix}_init(&pa, &sa) != 0 || {prefix}_init(&pb, &sb) != 0) {{
    printf("INIT FAILED\\n");
    return 2;
  }}
  for (k = 0; k < N_TICKS; ++k) {{
    step(&sa, &pa, 0, k, &out_a_inter[k]);
    step(&sb, &pb, 1, k, &out_b_inter[k]);
  }}

  memset(&sa, 0xA5, sizeof sa); /* fresh state: nothing may survive init */
  if ({prefix}_init(&pa, &sa) != 0) return 2;
  for (k = 0; k < N_TICKS; ++k) step(&sa, &pa, 0, k, &out_a_alone[k]);
  memset(&sb, 0x5A, sizeof sb);
  if ({prefix}_init(&pb, &sb) != 0) return 2;
  for (k = 0; k < N_TICKS; ++k) step(&sb, &pb, 1, k, &out_b_alone[k]);

  if (memcmp(out_a_inter, out_a_alone, sizeof out_a_inter) != 0) {{
    explain("A interleaved vs A alone", out_a_inter, out_a_alone);
    rc = 3;
  }}
  if (memcmp(out_b_inter, out_b_alone, sizeof out_b_inter) != 0) {{
    explain("B interleaved vs B alone", out_b_inter, out_b_alone);
    rc = rc ? rc : 4;
  }}
  for (k = 0; k < N_TICKS; ++k) {{
    safe_a += (out_a_alone[k].status & SAFE_MASK) != 0;
    safe_b += (out_b_alone[k].status & SAFE_MASK) != 0;
    flagged += (out_a_alone[k].status != 0) + (out_b_alone[k].status != 0);
    if (k > 0) changed_a += memcmp(&out_a_alone[k], &out_a_alone[k - 1], sizeof out_a_alone[k]) != 0;
  }}
  printf("ticks=%d a_b_differ=%d safe_a=%d safe_b=%d changed_a=%d flagged=%d\\n", N_TICKS,
         count_differing(out_a_alone, out_b_alone), safe_a, safe_b, changed_a, flagged);
  return rc;
}}
"""


@pytest.fixture(scope="module")
def two_instances_exe(arm_generated, arm_variant, tmp_path_factory):
    manifest = _manifest(arm_generated)
    cc = _require_tool("gcc")
    build_dir = tmp_path_factory.mktemp("two-instances")
    driver = build_dir / "two_instances.c"
    driver.write_text(render_two_instances_driver(manifest, arm_variant))
    exes = {}

    def build(real: str) -> Path:
        if real not in exes:
            exe = build_dir / f"two_instances_{real}"
            cmd = [cc, "-O2", *STRICT_FLAGS, f"-DVDC_REAL={real}", "-I", str(arm_generated), str(driver),
                   *[str(arm_generated / s) for s in manifest["sources"]], "-o", str(exe), "-lm"]  # fmt: skip
            result = subprocess.run(cmd, capture_output=True, text=True)
            assert result.returncode == 0, f"driver build failed:\n$ {' '.join(cmd)}\n{result.stderr}"
            exes[real] = exe
        return exes[real]

    return build


def _parse_summary(stdout: str) -> dict[str, int]:
    line = [ln for ln in stdout.splitlines() if ln.startswith("ticks=")]
    assert line, f"driver printed no summary:\n{stdout}"
    return {k: int(v) for k, v in (item.split("=") for item in line[-1].split())}


@reals
@pytest.mark.parametrize("mode", list(SCENARIOS.values()), ids=list(SCENARIOS))
def test_two_instances_interleaved_equal_alone_in_c(two_instances_exe, real, mode):
    exe = two_instances_exe(real)
    result = subprocess.run([str(exe), str(mode)], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, f"exit {result.returncode}:\n{result.stdout}{result.stderr}"
    summary = _parse_summary(result.stdout)
    # not vacuous: the instances really are different, running, and time-varying
    assert summary["a_b_differ"] == N_TICKS, f"A and B outputs coincide on some ticks: {result.stdout}"
    assert summary["safe_a"] == 0 and summary["safe_b"] == 0, f"safe state was commanded: {result.stdout}"
    assert summary["changed_a"] == N_TICKS - 1, f"outputs did not vary tick to tick: {result.stdout}"
    if mode & LINEAR_VALVES:
        assert summary["flagged"] == 0, f"status bits set although the valves are linear: {result.stdout}"


def test_driver_input_plan_respects_ranges(arm_generated, arm_variant):
    manifest = _manifest(arm_generated)
    plan = input_plan(manifest, arm_variant)
    assert set(plan) == {s["name"] for s in manifest["inputs"]}
    limits = {link.joint.name: link.joint.limits for link in arm_variant.links}
    for name, (wave, order, offset) in plan.items():
        lo, hi = wave.bias - abs(wave.amp) + min(offset, 0), wave.bias + abs(wave.amp) + max(offset, 0)
        if name.startswith(("p_a.", "p_b.")):
            assert 1.0e6 <= lo and hi <= 19.0e6, name
        elif order == 0 and name.split(".")[0] in ("q", "q_d"):
            lim = limits[name.split(".", 1)[1]]
            assert lim.lower < lo and hi < lim.upper, name


# ---------------------------------------------------------------------------------------
# 5. two instances from Python
# ---------------------------------------------------------------------------------------
def _py_inputs(controller, plan, inst: int, k: int, ts: float):
    t = ts * k
    values = {name: wave.py(t, order) + (offset if inst else 0.0) for name, (wave, order, offset) in plan.items()}
    sensors = np.array([values[n] for n in controller.sensor_names])
    references = np.array([values[n] for n in controller.reference_names])
    return sensors, references


def _run(controller, plan, inst: int, ts: float, ticks: int):
    outs = []
    for k in range(ticks):
        values, status = controller.step_raw(*_py_inputs(controller, plan, inst, k, ts))
        outs.append(np.append(values, float(status)))
    return np.array(outs)


@pytest.mark.parametrize("mode", list(SCENARIOS.values()), ids=list(SCENARIOS))
def test_two_python_controllers_interleaved_equal_alone(arm_generated, arm_variant, mode):
    from vdc_compose import Controller

    manifest = _manifest(arm_generated)
    plan = input_plan(manifest, arm_variant)
    ts = float(manifest["sample_time_s"])
    a, b = Controller(arm_generated), Controller(arm_generated)
    for c in (a, b):
        configure(c, manifest, mode)
        assert c.reset() == 0

    ticks = 200
    inter_a, inter_b = [], []
    for k in range(ticks):
        for c, inst, sink in ((a, 0, inter_a), (b, 1, inter_b)):
            values, status = c.step_raw(*_py_inputs(c, plan, inst, k, ts))
            sink.append(np.append(values, float(status)))
    inter_a, inter_b = np.array(inter_a), np.array(inter_b)

    assert a.reset() == 0 and b.reset() == 0
    alone_a = _run(a, plan, 0, ts, ticks)
    alone_b = _run(b, plan, 1, ts, ticks)

    assert inter_a.tobytes() == alone_a.tobytes(), "instance A depends on instance B"
    assert inter_b.tobytes() == alone_b.tobytes(), "instance B depends on instance A"
    assert np.all(np.any(alone_a != alone_b, axis=1)), "A and B coincide on some ticks: test is vacuous"
    safe_mask = sum(1 << bit["bit"] for bit in manifest["status_bits"] if bit["safe_state"])
    for run in (alone_a, alone_b):
        assert np.all(np.isfinite(run))
        assert not np.any(run[:, -1].astype(np.int64) & safe_mask), "safe state was commanded"
        if mode & LINEAR_VALVES:
            assert np.all(run[:, -1] == 0), "status bits set although the valves are linear"


def test_python_instance_matches_fresh_instance(arm_generated, arm_variant):
    """A controller reset after a run behaves exactly as a newly constructed one."""
    from vdc_compose import Controller

    manifest = _manifest(arm_generated)
    plan = input_plan(manifest, arm_variant)
    ts = float(manifest["sample_time_s"])
    used = Controller(arm_generated)
    _run(used, plan, 1, ts, 50)
    assert used.reset() == 0
    fresh = Controller(arm_generated)
    assert _run(used, plan, 0, ts, 50).tobytes() == _run(fresh, plan, 0, ts, 50).tobytes()
