"""The committed generated C on the PLC-class targets: aarch64 and 32-bit ARM (hard float).

* every shipped folder ``generated/<variant>/`` builds with its own Makefile under the Debian
  cross compilers with ``-std=c99 -Wall -Wextra -Werror -pedantic``, in double and in
  single precision (``VDC_REAL=float``, which the Makefile pairs with ``VDC_FLOAT_MATH``),
  into objects of the target's architecture (and, on ARM, of the hard-float ABI);
* a small replay program, linked statically against that library, runs under qemu-user
  and gives the same outputs as the same program built for the host, on the same inputs:
  a two-second trajectory inside the joint limits with every adaptation switched on.

Tolerance, per output signal: ``max |target - host| <= rtol * scale`` over the run, with
scale = ``max |host|`` (norm-wise, so a signal crossing zero is not judged by its smallest
values) or, for an adapted estimate, at least its projection band ``upper - lower`` (an
estimate that is never excited sits at its nominal 0 plus rounding noise, ~1e-20); rtol is
``1e-12`` in double and ``1e-5`` in float, and status words must be equal. The arithmetic is
IEEE on all three (SSE2, AArch64 FP, VFP; no FMA contraction under ``-std=c99``); what
differs is each target's libm, whose sin, cos, tanh, ... are not correctly rounded and are
built differently per architecture (1 ulp per call). The step amplifies that ulp: the valve
inverse divides by square roots of pressure drops, the friction switch is
``tanh(v / 0.5 mm/s)``, the required-force derivative divides a difference by the 1 ms
period, and adaptation carries it from tick to tick. Measured (2000 ticks, adaptation on):
aarch64 is bit-identical to x86-64 in both precisions; 32-bit ARM differs in double by at
most 9e-15 (about 40 ulp, the Cartesian variants), in float not at all. The bounds allow
100x that amplification in double (1e-12) and 40 ulp x 4 in float (1e-5, with 6e-8 per ulp),
and still catch a real difference: one kernel constant off by 1e-6 shows as 6e-7
(``test_the_comparison_sees_a_small_difference``); a wrong type size, struct layout or an
uninitialised read would show far above that.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from manifest_signals import band_of_estimates, variant_file
from toolchains import require_tool

REPO = Path(__file__).resolve().parents[1]
GENERATED = REPO / "generated"
STRICT_CFLAGS = "-O2 -std=c99 -Wall -Wextra -Werror -pedantic"
REALS = ("double", "float")
RTOL = {"double": 1e-12, "float": 1e-5}
TICKS = 2000


@dataclass(frozen=True)
class Target:
    name: str
    triplet: str
    qemu: str
    elf_machine: str  # the "Machine:" line of readelf -h
    packages: str

    @property
    def cc(self) -> str:
        return f"{self.triplet}-gcc"

    @property
    def ar(self) -> str:
        return f"{self.triplet}-ar"


TARGETS = (
    Target("aarch64", "aarch64-linux-gnu", "qemu-aarch64-static", "AArch64", "gcc-aarch64-linux-gnu"),
    Target("armhf", "arm-linux-gnueabihf", "qemu-arm-static", "ARM", "gcc-arm-linux-gnueabihf"),
)
VARIANTS = sorted(p.parent.name for p in GENERATED.glob("*/manifest.json"))
# The default run cross-compiles and replays a representative set: the flagship (rigid
# links, cylinders, slew actuator), the gear backlash inverse, and the series-elastic
# actuator with its VDC and its linear law. The others (the synthetic chains repeat the
# flagship's kinds 6, 12, 24 times; the Cartesian, floating, grapple, wrist and motor
# folders, about 95 s of one worker) are marked slow and run by .ci/run in a step of their own.
DEFAULT_VARIANTS = ("hiab033_arm", "hiab033_backlash", "hsea_1dof", "hsea_1dof_linear")
SLOW_VARIANTS = tuple(v for v in VARIANTS if v not in DEFAULT_VARIANTS)


def manifest_of(name: str) -> dict:
    return json.loads((GENERATED / name / "manifest.json").read_text())


# ---------------------------------------------------------------------------------------
# the replay program (rendered per variant from its manifest)
# ---------------------------------------------------------------------------------------
def replay_source(manifest: dict) -> str:
    """stdin: rows of little-endian doubles, one per input in manifest order; stdout: rows of
    doubles, one per output in manifest order with the status word last. ``argv[1] == "adapt"``
    switches every adaptation group on."""
    prefix = manifest["prefix"]
    inputs = manifest["inputs"]
    outputs = [o for o in manifest["outputs"] if o["kind"] != "status"]
    adapt = [f"    p.{q['subsystem']}.{q['field']} = 1;" for q in manifest["parameters"]
             if q["field"].endswith("_adapt")]  # fmt: skip
    fill = [f"    {'in' if s['kind'] == 'sensor' else 'ref'}.{s['c_field']} = (VDC_REAL)row[{i}];"
            for i, s in enumerate(inputs)]  # fmt: skip
    copy = [f"    res[{i}] = (double)out.{o['c_field']};" for i, o in enumerate(outputs)]
    nl = "\n"
    return f"""/* Replay of {prefix} for the cross-target comparison; rendered by tests/test_cross_targets.py. */
#include "{manifest["header"]}"

#include <stdio.h>
#include <string.h>

int main(int argc, char **argv) {{
  static {prefix}_params_t p;
  static {prefix}_state_t s;
  {prefix}_sensors_t in;
  {prefix}_references_t ref;
  {prefix}_outputs_t out;
  double row[{len(inputs)}], res[{len(outputs) + 1}];
  const unsigned one = 1u;
  if (*(const unsigned char *)&one != 1u) return 5; /* the byte stream is little-endian */
  p = {prefix}_default_params;
  if (argc > 1 && strcmp(argv[1], "adapt") == 0) {{
{nl.join(adapt)}
  }}
  if ({prefix}_init(&p, &s) != 0) return 3;
  while (fread(row, sizeof row[0], {len(inputs)}, stdin) == {len(inputs)}) {{
{nl.join(fill)}
    {prefix}_step(&s, &p, &in, &ref, &out);
{nl.join(copy)}
    res[{len(outputs)}] = (double)out.status;
    if (fwrite(res, sizeof res[0], {len(outputs) + 1}, stdout) != {len(outputs) + 1}) return 4;
  }}
  return 0;
}}
"""


def _wave(t, centre, amplitude, hz, phase, order):
    w = 2 * math.pi * hz
    if order == 0:
        return centre + amplitude * np.sin(w * t + phase)
    if order == 1:
        return amplitude * w * np.cos(w * t + phase)
    return -amplitude * w * w * np.sin(w * t + phase)


def input_rows(manifest: dict, variant, tcp: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """A smooth trajectory well inside the limits (rows = ticks, columns = manifest inputs).

    Cartesian references follow ``tcp`` (the controller's own ``x.tcp.*`` output along the same
    trajectory, from a first host run) plus a 1 cm wave; without it they are 0. Unknown signal
    names fail loudly so a new input kind gets a deliberate rule.
    """
    ts = float(manifest["sample_time_s"])
    t = np.arange(TICKS) * ts
    limits = {link.joint.name: link.joint.limits for link in variant.links if link.joint is not None}
    p_s, p_t = variant.hydraulics.supply_pressure, variant.hydraulics.tank_pressure
    columns = []
    for i, sig in enumerate(manifest["inputs"]):
        name = sig["name"]
        head, _, tail = name.partition(".")
        hz, phase = 0.4 + 0.05 * i, 0.7 * i
        if head in ("q", "dq") and tail in limits:
            lim = limits[tail]
            centre, amp = 0.5 * (lim.lower + lim.upper), 0.15 * (lim.upper - lim.lower)
            columns.append(_wave(t, centre, amp, 0.5, 0.3 * len(tail), 0 if head == "q" else 1))
        elif head in ("q_d", "dq_d", "ddq_d") and tail in limits:
            lim = limits[tail]
            centre, amp = 0.5 * (lim.lower + lim.upper), 0.15 * (lim.upper - lim.lower)
            order = ("q_d", "dq_d", "ddq_d").index(head)
            columns.append(_wave(t, centre, amp, 0.5, 0.3 * len(tail), order) + _wave(t, 0, 0.02, 0.3, 0, order))
        elif head in ("p_a", "p_b"):
            columns.append(_wave(t, 0.5 * (p_s + p_t), 0.4 * (p_s - p_t), 0.7 + 0.1 * i, phase, 0))
        elif name == "p_s":
            columns.append(np.full(TICKS, p_s))
        elif name == "p_t":
            columns.append(np.full(TICKS, p_t))
        elif head in ("v_base", "pose_base"):
            columns.append(_wave(t, 0.0, 0.02, hz, phase, 0))
        elif head == "dv_base":
            columns.append(_wave(t, 0.0, 0.02, hz, phase, 1))
        elif head in ("x_sp", "dx_sp"):  # series elastic actuator: spring compression inside its range
            columns.append(_wave(t, 0.004, 0.003, hz, phase, 0 if head == "x_sp" else 1))
        elif head in ("x_d", "dx_d", "ddx_d") and tail.startswith("tcp."):
            order = ("x_d", "dx_d", "ddx_d").index(head)
            track = np.zeros(TICKS) if tcp is None else tcp["x." + tail]
            for _ in range(order):
                track = np.gradient(track, ts)
            columns.append(track + _wave(t, 0.0, 0.01, 0.3, 0, order))
        else:
            pytest.fail(f"no input rule for manifest input '{name}' ({sig['kind']}): extend input_rows")
    return np.column_stack(columns)


# ---------------------------------------------------------------------------------------
# builds (one per variant x target x precision, shared by the tests below)
# ---------------------------------------------------------------------------------------
@dataclass
class Build:
    library: Path | None
    replay: Path | None
    log: str


def _build(folder: Path, work: Path, cc: str, ar: str, real: str) -> Build:
    """The variant's Makefile (strict flags) into a static library, then the replay, static."""
    manifest = json.loads((folder / "manifest.json").read_text())
    src = work / "src"
    shutil.copytree(folder, src, ignore=shutil.ignore_patterns("bench", "*.o", "*.a", "*.so"))
    make = ["make", "-s", "-j2", "-C", str(src), f"CC={cc}", f"AR={ar}", f"VDC_REAL={real}",
            f"CFLAGS={STRICT_CFLAGS}", f"lib{manifest['prefix']}.a"]  # fmt: skip
    built = subprocess.run(make, capture_output=True, text=True)
    if built.returncode != 0:
        return Build(None, None, f"$ {' '.join(make)}\n{built.stdout}{built.stderr}")
    library = src / f"lib{manifest['prefix']}.a"
    (work / "replay.c").write_text(replay_source(manifest))
    math_flags = ["-DVDC_FLOAT_MATH"] if real == "float" else []
    link = [cc, *STRICT_CFLAGS.split(), f"-DVDC_REAL={real}", *math_flags, "-I", str(src), str(work / "replay.c"),
            str(library), "-static", "-lm", "-o", str(work / "replay")]  # fmt: skip
    linked = subprocess.run(link, capture_output=True, text=True)
    if linked.returncode != 0:
        return Build(library, None, f"$ {' '.join(link)}\n{linked.stderr}")
    return Build(library, work / "replay", "")


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    """``builds(variant, target_or_None, real)`` -> Build; None is the host (gcc)."""
    cache: dict[tuple[str, str, str], Build] = {}

    def get(variant: str, target: Target | None, real: str) -> Build:
        key = (variant, target.name if target else "host", real)
        if key not in cache:
            if target is None:
                cc, ar = require_tool("gcc", "gcc"), require_tool("ar", "binutils")
            else:
                cc, ar = require_tool(target.cc, target.packages), require_tool(target.ar, target.packages)
            work = tmp_path_factory.mktemp(f"{key[0]}-{key[1]}-{real}")
            cache[key] = _build(GENERATED / variant, work, cc, ar, real)
        return cache[key]

    return get


def compare(manifest: dict, expected: np.ndarray, got: np.ndarray) -> tuple[float, str | None, int]:
    """(worst relative difference, its signal, ticks whose status differs); see the module doc."""
    names = [o["name"] for o in manifest["outputs"]]
    status = names.index("status")
    band = band_of_estimates(manifest)  # an estimate is judged against its projection band
    # A joint torque is judged against the largest joint torque: a passive joint's tau_r is
    # zero by construction (P-I eq. 46), so its own size is rounding noise, 1e-13 N m.
    torques = [j for j, n in enumerate(names) if n.startswith("tau_r.")]
    torque_scale = float(np.max(np.abs(expected[:, torques]))) if torques else 0.0
    worst, worst_name = 0.0, None
    for j, name in enumerate(names):
        if j == status:
            continue
        scale = max(np.max(np.abs(expected[:, j])), band.get(name, 0.0),
                    torque_scale if name.startswith("tau_r.") else 0.0)  # fmt: skip
        err = np.max(np.abs(got[:, j] - expected[:, j]))
        relative = err / scale if scale > 0 else (0.0 if err == 0 else math.inf)
        if relative > worst:
            worst, worst_name = relative, name
    return worst, worst_name, int(np.count_nonzero(got[:, status] != expected[:, status]))


def run_replay(exe: Path, rows: np.ndarray, n_out: int, qemu: str | None = None) -> np.ndarray:
    cmd = ([qemu] if qemu else []) + [str(exe), "adapt"]
    result = subprocess.run(cmd, input=np.ascontiguousarray(rows, dtype="<f8").tobytes(), capture_output=True,
                            timeout=600)  # fmt: skip
    assert result.returncode == 0, f"{' '.join(cmd)} exited {result.returncode}: {result.stderr.decode()[-2000:]}"
    out = np.frombuffer(result.stdout, dtype="<f8")
    assert out.size == rows.shape[0] * n_out, f"{out.size} values for {rows.shape[0]} rows x {n_out}"
    return out.reshape(rows.shape[0], n_out)


@pytest.fixture(scope="module")
def trajectories(builds):
    """variant -> input rows (Cartesian references from a first host run along the same path)."""
    from vdc_compose.variant import load_variant

    cache: dict[str, np.ndarray] = {}

    def get(variant: str) -> np.ndarray:
        if variant not in cache:
            manifest = manifest_of(variant)
            loaded = load_variant(variant_file(REPO, variant))
            rows = input_rows(manifest, loaded)
            names = [o["name"] for o in manifest["outputs"]]
            if any(n.startswith("x.tcp.") for n in names):
                host = builds(variant, None, "double")
                assert host.replay is not None, host.log
                first = run_replay(host.replay, rows, len(names))
                rows = input_rows(manifest, loaded, {n: first[:, j] for j, n in enumerate(names)})
            cache[variant] = rows
        return cache[variant]

    return get


targets = pytest.mark.parametrize("target", TARGETS, ids=[t.name for t in TARGETS])
reals = pytest.mark.parametrize("real", REALS)
variants = pytest.mark.parametrize(
    "variant", [pytest.param(v, marks=pytest.mark.slow) if v in SLOW_VARIANTS else v for v in VARIANTS]
)


# ---------------------------------------------------------------------------------------
# tests
# ---------------------------------------------------------------------------------------
def test_every_shipped_variant_is_covered():
    shipped = {p.stem for p in (REPO / "variants").glob("*.yaml")}
    for folder in ("synthetic", "linear"):  # the scaling chains; the uncertified linear HSEA twin
        shipped |= {p.stem for p in (REPO / "variants" / folder).glob("*.yaml")}
    assert shipped and set(VARIANTS) == shipped, f"generated/ folders {VARIANTS} vs variant files {sorted(shipped)}"
    assert set(DEFAULT_VARIANTS) <= shipped, f"default cross-target set {DEFAULT_VARIANTS} names a folder not shipped"


@variants
@targets
@reals
def test_strict_cross_compile(builds, variant, target, real):
    build = builds(variant, target, real)
    assert build.library is not None, build.log
    readelf = require_tool("readelf", "binutils")
    members = subprocess.run([target.ar, "t", str(build.library)], capture_output=True, text=True, check=True)
    objects = members.stdout.split()
    assert len(objects) == len(manifest_of(variant)["sources"]), objects
    header = subprocess.run([readelf, "-h", str(build.library)], capture_output=True, text=True, check=True).stdout
    machines = {line.split(":", 1)[1].strip() for line in header.splitlines() if line.strip().startswith("Machine:")}
    assert machines == {target.elf_machine}, f"objects built for {machines}, expected {target.elf_machine}"
    if target.name == "armhf":  # hard-float calling convention: doubles passed in VFP registers
        attributes = subprocess.run([readelf, "-A", str(build.library)], capture_output=True, text=True).stdout
        assert "Tag_ABI_VFP_args: VFP registers" in attributes, attributes[:2000]


@variants
@targets
@reals
def test_qemu_replay_matches_host(builds, trajectories, variant, target, real):
    qemu = require_tool(target.qemu, "qemu-user-static")
    cross, host = builds(variant, target, real), builds(variant, None, real)
    assert cross.replay is not None, cross.log
    assert host.replay is not None, host.log
    manifest = manifest_of(variant)
    names = [o["name"] for o in manifest["outputs"]]
    rows = trajectories(variant)
    expected = run_replay(host.replay, rows, len(names))
    got = run_replay(cross.replay, rows, len(names), qemu)

    assert np.all(np.isfinite(expected)) and np.all(np.isfinite(got))
    status = names.index("status")
    safe_mask = sum(1 << b["bit"] for b in manifest["status_bits"] if b["safe_state"])
    assert not np.any(expected[:, status].astype(np.int64) & safe_mask), "the host run hit the safe state"
    moved = [n for j, n in enumerate(names) if j != status and np.ptp(expected[:, j]) > 0]
    assert len(moved) > len(names) // 3, "most outputs are constant along the trajectory: the check is vacuous"
    worst, worst_name, status_ticks = compare(manifest, expected, got)
    print(f"{variant} {target.name} {real}: worst relative difference {worst:.3g} ({worst_name})")
    assert status_ticks == 0, f"status differs on {status_ticks} ticks"
    assert worst <= RTOL[real], f"{worst_name}: relative difference {worst:.3g} > {RTOL[real]:g} on {target.name}"


def test_the_comparison_sees_a_small_difference(builds, trajectories, tmp_path):
    """Live check: the aarch64 replay of a copy whose lift-cylinder geometry is off by 1e-6
    (one constant of the kernel) fails the double tolerance against the unmodified host build."""
    target = TARGETS[0]
    qemu = require_tool(target.qemu, "qemu-user-static")
    cc, ar = require_tool(target.cc, target.packages), require_tool(target.ar, target.packages)
    folder = tmp_path / "hiab033_arm"
    shutil.copytree(GENERATED / "hiab033_arm", folder, ignore=shutil.ignore_patterns("bench"))
    # the copies of the lift cylinder's control kernel the step runs (codegen/trigonometry.py),
    # plain and fused with the friction update (codegen/fusion.py), whichever the replay uses
    kernel = folder / "hiab033_arm_folded.c"
    text = kernel.read_text()
    for copy in ("shared_trig:", "shared_trig_adapting:"):
        at = text.index("=2.;\n", text.index(f"/* hiab033_arm_lift_cylinder_control_{copy}"))
        text = text[:at] + "=2.000002;\n" + text[at + len("=2.;\n") :]
    kernel.write_text(text)
    (tmp_path / "work").mkdir()
    sabotaged = _build(folder, tmp_path / "work", cc, ar, "double")
    host = builds("hiab033_arm", None, "double")
    assert sabotaged.replay is not None and host.replay is not None, sabotaged.log + host.log
    manifest = manifest_of("hiab033_arm")
    rows, n = trajectories("hiab033_arm"), len(manifest["outputs"])
    worst, worst_name, status_ticks = compare(
        manifest, run_replay(host.replay, rows, n), run_replay(sabotaged.replay, rows, n, qemu)
    )
    print(f"planted 1e-6 geometry error: worst relative difference {worst:.3g} ({worst_name})")
    assert worst > 1e3 * RTOL["double"], f"a 1e-6 model change gives only {worst:.3g}: the comparison is blind"
