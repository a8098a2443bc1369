"""The pipeline end to end: load -> decompose -> derive -> emit -> write (DESIGN.md).

The one module that imports both ``codegen`` and ``sim``: a test bench is recorded by
simulating a scenario, and a scenario that needs a second controller gets it composed here.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from vdc_compose.codegen import stack_usage, writer
from vdc_compose.codegen import testbench as bench
from vdc_compose.codegen.emit import Emission, finish, input_hash, render
from vdc_compose.codegen.fused_step import FOLDER_SUFFIX, fused_hash, render_fused
from vdc_compose.codegen.proof import render_certificate
from vdc_compose.codegen.testbench import TestbenchError, TestbenchRequest
from vdc_compose.codegen.writer import write_folder_atomically
from vdc_compose.derive import Derivation, derive
from vdc_compose.prove import Certificate, prove
from vdc_compose.runtime.controller import read_manifest
from vdc_compose.sog import build_sog
from vdc_compose.variant import load_variant
from vdc_compose.variant.format import Variant


@dataclass(frozen=True)
class ComposeResult:
    target: Path
    written: bool  # False when the existing folder was already up to date
    files: int
    input_hash: str
    certificate: Certificate | None = None


class ProofRefuted(Exception):
    """The variant's stability certificate fails: no code is written."""

    def __init__(self, certificate: Certificate):
        self.certificate = certificate
        super().__init__("; ".join(certificate.failures))


def derive_variant(variant: str | Path | Variant, strict: bool = False) -> Derivation:
    """Load (unless already a ``Variant``; ``strict``: implausible values are errors), decompose
    and derive a variant."""
    model = variant if isinstance(variant, Variant) else load_variant(variant, strict=strict)
    return derive(build_sog(model))


def _up_to_date(target: Path, digest: str) -> bool:
    """True if ``target`` is a complete compose output (every file's sha256 as its marker
    records) of the input hash ``digest``."""
    if not writer.verify(target, "compose"):
        return False
    try:
        return json.loads((target / "manifest.json").read_text())["input_hash"] == digest
    except (OSError, ValueError, KeyError, TypeError):
        return False


def compose(variant_path: str | Path | Variant, out_dir: str | Path = "generated", force: bool = False,
            testbench: TestbenchRequest | None = None, strict: bool = False,
            by_hash: bool = False, fuse: bool = False) -> ComposeResult:  # fmt: skip
    """Write ``out_dir/<variant>/``; skip when its input hash is unchanged. With
    ``testbench``, also the C test bench of that scenario (recorded by simulating it);
    with ``strict``, implausible values (variant/plausible.py) are errors; with ``by_hash``,
    into ``out_dir/<variant>-<input hash>/`` (the build cache: two versions of a variant of one
    name, from two checkouts or two edits, never share a folder); with ``fuse``, the fused
    emission (codegen/fused_step.py) into ``out_dir/<variant>-fused/``."""
    derivation = derive_variant(variant_path, strict=strict)
    if testbench is not None:
        testbench = check_testbench_request(testbench, derivation.sog.variant)
    digest = input_hash(derivation, testbench)
    name = derivation.prefix
    if fuse:
        digest, name = fused_hash(digest), name + FOLDER_SUFFIX
    target = Path(out_dir) / (f"{name}-{digest[:16]}" if by_hash else name)
    writer.recover_swap(target)  # a swap cut short by a crash: the complete copy back in place
    writer.user_files(target, "compose")  # refuse a folder of the user's before any work
    if not force and _up_to_date(target, digest):
        return ComposeResult(target, False, 0, digest)
    emission = render_fused(derivation) if fuse else render(derivation)
    # gcc measures the stack usage of the sources in the background while we prove
    pending = stack_usage.start(emission.files, emission.sources)
    try:
        certificate = prove(derivation)
        # A controller kind without a VDC proof (the linear P-V design) is written with a
        # proof.md that says so, and so is a "checked" certificate (an identity decided by a
        # floating-point test only, docs/certificate.md); a refuted certificate never is.
        if certificate.refuted:
            raise ProofRefuted(certificate)
        stack = pending.result()
    finally:
        pending.close()
    proof = render_certificate(certificate)
    files = finish(emission, proof, stack)
    if testbench is not None:
        files = finish(emission, proof, stack, _testbench(emission, files, testbench))
    write_folder_atomically(target, files)
    return ComposeResult(target, True, len(files), digest, certificate)


def _testbench(emission: Emission, files: dict[str, bytes], request: TestbenchRequest) -> bench.TestbenchFiles:
    """Simulate the scenario on the composed files (in a scratch folder) and render the bench."""
    from vdc_compose.codegen.emit import _environment

    with tempfile.TemporaryDirectory(prefix="vdc-testbench-") as scratch:
        folder = Path(scratch) / emission.derivation.prefix
        write_folder_atomically(folder, files)
        recording = _record(request, emission.derivation.sog.variant, folder)
        parameters = json.loads(files["manifest.json"])["parameters"]
    return bench.render(request, recording, emission.layout, _environment(), emission.context, parameters)


def scenarios_for(variant: Variant) -> list[str]:
    """Names of the shipped scenarios that run on ``variant`` (every name they use exists in it)."""
    from vdc_compose.scenario import ScenarioError, load_scenario, shipped_scenarios
    from vdc_compose.sim.scenario_run import bind

    fitting = []
    for name, path in shipped_scenarios().items():
        try:
            bind(load_scenario(path), variant)
        except ScenarioError:
            continue
        fitting.append(name)
    return fitting


def check_testbench_request(request: TestbenchRequest, variant: Variant) -> TestbenchRequest:
    """The request with its scenario resolved (a file or a shipped name): ScenarioError for a
    file that does not fit the variant, TestbenchError for an unknown name or a tick count < 1."""
    import hashlib

    from vdc_compose.scenario import ScenarioError
    from vdc_compose.sim.scenario_run import bind

    if request.ticks < 1:
        raise TestbenchError(f"--testbench-ticks must be at least 1, not {request.ticks}")
    try:
        spec = resolve_scenario(request.scenario)
    except ScenarioError as error:
        if error.location.file != Path(request.scenario):
            raise
        mine = scenarios_for(variant)
        valid = f"scenarios for {variant.name}: {', '.join(mine)}" if mine else f"no scenario fits {variant.name}"
        raise TestbenchError(f"--testbench: unknown scenario '{request.scenario}'; {valid}; or give a scenario "
                             "file (FILE.yaml)") from None  # fmt: skip
    bind(spec, variant, warn=True)  # every name it uses exists in the variant (file, line and field if not)
    source = spec.__dict__["_source"].root_file
    digest = hashlib.sha256(Path(source).read_bytes()).hexdigest()
    return TestbenchRequest(spec.name, request.ticks, str(source), digest)


def _record(request: TestbenchRequest, variant: Variant, generated_folder: Path):
    """Run the scenario on the composed folder and record its first VDC run's first ticks."""
    try:
        from vdc_compose.sim.recording import record_first_controller

        with record_first_controller(request.ticks) as recording:
            run_named_scenario(request.source or request.scenario, variant, generated_folder)
    except ImportError as exc:
        raise TestbenchError(f"the test bench records a simulation, which needs {exc.name or 'the simulator'}: "
                             "pip install 'vdc-compose[sim]'") from None  # fmt: skip
    if recording.recorded == 0:
        raise TestbenchError(f"scenario '{request.scenario}' ran no generated controller to record")
    return recording


def _companions(scenario, variant: Variant) -> dict[str, Path]:
    """The controllers a scenario's runs compose from the variant (the linear HSEA baseline),
    through ``compose`` into the build cache (cached by input hash like any variant)."""
    from vdc_compose.sim.scenario_run import companions

    return {name: compose_cached(other) for name, other in companions(scenario, variant).items()}


KEPT_VERSIONS = 8  # composed versions of one variant kept in the build cache


def compose_cached(variant: str | Path | Variant) -> Path:
    """Compose into the build cache, one folder per input hash, and return the folder; older
    versions of the same variant beyond the newest ``KEPT_VERSIONS`` are removed."""
    from vdc_compose.runtime.build import cache_dir

    root = cache_dir() / "generated"
    target = compose(variant, root, by_hash=True).target
    os.utime(target)  # in use: the newest
    prefix = target.name.rsplit("-", 1)[0]
    versions = []
    for folder in root.glob(f"{prefix}-*"):
        try:
            if folder.is_dir() and folder.name.rsplit("-", 1)[0] == prefix and not folder.name.startswith("."):
                versions.append((folder.stat().st_mtime, folder))
        except OSError:
            continue
    for _, old in sorted(versions, reverse=True)[KEPT_VERSIONS:]:
        if old != target:
            shutil.rmtree(old, ignore_errors=True)
    return target


def run_named_scenario(reference: str | Path, variant: Variant, generated: Path, progress=None):
    """Run a scenario (file or shipped name) on the controller composed in ``generated``."""
    from vdc_compose.sim.scenario_run import run_scenario

    spec = resolve_scenario(reference)
    return run_scenario(spec, variant, generated, progress, companions=_companions(spec, variant))


@dataclass(frozen=True)
class SimulationResult:
    result: object  # sim.result.ScenarioResult
    simulated_s: float
    wall_s: float
    # run -> status bit name -> seconds it was set (bits never set are left out): a run that sat
    # at an end stop or saturated its valves says so beside its metrics
    status_s: dict = field(default_factory=dict)


def resolve_scenario(reference: str | Path):
    """A scenario file (path) or a shipped scenario (name) as a ``Scenario``; ScenarioError
    (file, line, field) when it is unknown or broken."""
    from vdc_compose.scenario import ScenarioError, load_scenario, shipped_scenarios
    from vdc_compose.variant.loader import Location

    reference = str(reference)
    path = Path(reference)
    if reference.endswith((".yaml", ".yml")) or path.is_file():
        if not path.is_file():
            raise ScenarioError(Location(path, 1), "", "scenario file does not exist")
        return load_scenario(path)
    shipped = shipped_scenarios()
    if reference in shipped:
        return load_scenario(shipped[reference])
    raise ScenarioError(Location(Path(reference), 1), "", f"unknown scenario '{reference}'; shipped scenarios: "
                        f"{', '.join(sorted(shipped))}; or give a scenario file (FILE.yaml)")  # fmt: skip


def simulate(variant_path: str | Path, scenario: str | Path, plant: str = "auto", progress=None) -> SimulationResult:
    """Compose the variant (cached by input hash) and run the scenario on it: a scenario runs
    on any variant with the names it uses."""
    import time

    from vdc_compose.sim.plant_choice import PLANT_KIND
    from vdc_compose.sim.scenario_run import bind, run_scenario

    spec = resolve_scenario(scenario)
    variant = load_variant(variant_path)
    bind(spec, variant, warn=True)  # every name the scenario uses exists in the variant, before any work
    generated = compose_cached(variant_path)
    folders = _companions(spec, variant)
    token = PLANT_KIND.set(plant)
    start = time.perf_counter()
    try:
        result = run_scenario(spec, variant, generated, progress, companions=folders)
    finally:
        PLANT_KIND.reset(token)
    wall = time.perf_counter() - start
    simulated = sum(trace.time[-1] + trace.time[1] for trace in result.runs.values())
    return SimulationResult(result, float(simulated), wall, status_seconds(result, read_manifest(generated)))


def status_seconds(result, manifest: dict) -> dict[str, dict[str, float]]:
    """Per run, how long each status bit of the controller's word was set [s] (manifest
    ``status_bits``; one tick counts one control period)."""
    import numpy as np

    out = {}
    for name, trace in result.runs.items():
        status = np.asarray(trace.status, dtype=np.int64)
        if status.size < 2 or not status.any():
            continue
        period = float(trace.time[1] - trace.time[0])
        seen = {bit["name"]: round(float(np.count_nonzero(status & (1 << bit["bit"]))) * period, 6)
                for bit in manifest["status_bits"]}  # fmt: skip
        out[name] = {bit: seconds for bit, seconds in seen.items() if seconds > 0}
    return out


__all__ = ["ComposeResult", "ProofRefuted", "SimulationResult", "TestbenchError", "TestbenchRequest",
           "check_testbench_request", "compose", "derive_variant", "resolve_scenario", "run_named_scenario",
           "scenarios_for", "simulate"]  # fmt: skip
