"""The pipeline end to end: load -> decompose -> derive -> emit -> write (DESIGN.md)."""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

from vdc_compose.codegen import stack_usage, writer
from vdc_compose.codegen import testbench as bench
from vdc_compose.codegen.emit import Emission, finish, input_hash, render
from vdc_compose.codegen.testbench import TestbenchError, TestbenchRequest
from vdc_compose.codegen.writer import write_folder_atomically
from vdc_compose.derive import Derivation, derive
from vdc_compose.prove import Certificate, prove, render_certificate
from vdc_compose.sog import build_sog
from vdc_compose.variant import load_variant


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


def derive_variant(path: str | Path, strict: bool = False) -> Derivation:
    """Load (``strict``: implausible values are errors), decompose and derive a variant."""
    return derive(build_sog(load_variant(path, strict=strict)))


def _up_to_date(target: Path, digest: str) -> bool:
    """True if ``target`` is a complete compose output (every file's sha256 as its marker
    records) of the input hash ``digest``."""
    if not writer.verify(target, "compose"):
        return False
    try:
        return json.loads((target / "manifest.json").read_text())["input_hash"] == digest
    except (OSError, ValueError, KeyError, TypeError):
        return False


def compose(variant_path: str | Path, out_dir: str | Path = "generated", force: bool = False,
            testbench: TestbenchRequest | None = None, strict: bool = False) -> ComposeResult:  # fmt: skip
    """Write ``out_dir/<variant>/``; skip when its input hash is unchanged. With
    ``testbench``, also the C test bench of that scenario (recorded by simulating it);
    with ``strict``, implausible values (variant/plausible.py) are errors."""
    derivation = derive_variant(variant_path, strict=strict)
    if testbench is not None:
        bench.check_request(testbench, derivation.sog.variant.name)
    target = Path(out_dir) / derivation.prefix
    digest = input_hash(derivation, testbench)
    writer.recover_swap(target)  # a swap cut short by a crash: the complete copy back in place
    writer.user_files(target, "compose")  # refuse a folder of the user's before any work
    if not force and _up_to_date(target, digest):
        return ComposeResult(target, False, 0, digest)
    emission = render(derivation)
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
        recording = bench.record(request, emission.derivation.sog.variant, folder)
        parameters = json.loads(files["manifest.json"])["parameters"]
    return bench.render(request, recording, emission.layout, _environment(), emission.context, parameters)


@dataclass(frozen=True)
class SimulationResult:
    result: object  # sim.scenarios.ScenarioResult
    simulated_s: float
    wall_s: float


def resolve_scenario(reference: str | Path):
    """A scenario file (path), a shipped scenario file (name), or a Python scenario (name):
    returns ``("file", Scenario)`` or ``("python", spec)``; ScenarioError when unknown."""
    from vdc_compose.scenario import ScenarioError, load_scenario, shipped_scenarios
    from vdc_compose.sim.scenarios import SCENARIOS
    from vdc_compose.variant.loader import Location

    reference = str(reference)
    path = Path(reference)
    if reference.endswith((".yaml", ".yml")) or path.is_file():
        if not path.is_file():
            raise ScenarioError(Location(path, 1), "", "scenario file does not exist")
        return "file", load_scenario(path)
    shipped = shipped_scenarios()
    if reference in shipped:
        return "file", load_scenario(shipped[reference])
    if reference in SCENARIOS:
        return "python", SCENARIOS[reference]
    names = sorted({*shipped, *SCENARIOS})
    raise ScenarioError(Location(Path(reference), 1), "", f"unknown scenario '{reference}'; shipped scenarios: "
                        f"{', '.join(names)}; or give a scenario file (FILE.yaml)")  # fmt: skip


def simulate(variant_path: str | Path, scenario: str | Path, plant: str = "auto", progress=None) -> SimulationResult:
    """Compose the variant (cached by input hash) and run the scenario on it: a scenario file
    runs on any variant with the names it uses; a Python scenario only on its own variant."""
    import time

    from vdc_compose.runtime.build import cache_dir
    from vdc_compose.scenario import ScenarioError
    from vdc_compose.sim.scenario_run import bind, run_scenario
    from vdc_compose.sim.scenarios import PLANT_KIND
    from vdc_compose.variant.loader import Location

    kind, spec = resolve_scenario(scenario)
    variant = load_variant(variant_path)
    if kind == "python" and variant.name != spec.variant:
        raise ScenarioError(Location(Path(str(scenario)), 1), "", f"scenario '{spec.name}' is still Python code "
                            f"written for variant '{spec.variant}', not '{variant.name}'")  # fmt: skip
    if kind == "file":
        bind(spec, variant)  # every name the scenario uses exists in the variant, before any work
    generated = compose(variant_path, cache_dir() / "generated").target
    token = PLANT_KIND.set(plant)
    start = time.perf_counter()
    try:
        if kind == "file":
            result = run_scenario(spec, variant, generated, progress)
        else:
            result = spec.run(generated, variant, progress)
    finally:
        PLANT_KIND.reset(token)
    wall = time.perf_counter() - start
    simulated = sum(trace.time[-1] + trace.time[1] for trace in result.runs.values())
    return SimulationResult(result, float(simulated), wall)


__all__ = ["ComposeResult", "ProofRefuted", "SimulationResult", "TestbenchError", "TestbenchRequest", "compose",
           "derive_variant", "resolve_scenario", "simulate"]  # fmt: skip
