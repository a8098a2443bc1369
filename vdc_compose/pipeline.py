"""The pipeline end to end: load -> decompose -> derive -> emit -> write (DESIGN.md).

The one module that imports both ``codegen`` and ``sim``: a test bench is recorded by
simulating a scenario, and a scenario that needs a second controller gets it composed here.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

from vdc_compose.codegen import stack_usage, writer
from vdc_compose.codegen import testbench as bench
from vdc_compose.codegen.emit import Emission, finish, input_hash, render
from vdc_compose.codegen.proof import render_certificate
from vdc_compose.codegen.testbench import TestbenchError, TestbenchRequest
from vdc_compose.codegen.writer import write_folder_atomically
from vdc_compose.derive import Derivation, derive
from vdc_compose.prove import Certificate, prove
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
            testbench: TestbenchRequest | None = None, strict: bool = False) -> ComposeResult:  # fmt: skip
    """Write ``out_dir/<variant>/``; skip when its input hash is unchanged. With
    ``testbench``, also the C test bench of that scenario (recorded by simulating it);
    with ``strict``, implausible values (variant/plausible.py) are errors."""
    derivation = derive_variant(variant_path, strict=strict)
    if testbench is not None:
        check_testbench_request(testbench, derivation.sog.variant.name)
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
        recording = _record(request, emission.derivation.sog.variant, folder)
        parameters = json.loads(files["manifest.json"])["parameters"]
    return bench.render(request, recording, emission.layout, _environment(), emission.context, parameters)


def _scenarios() -> dict:
    from vdc_compose.sim.scenarios import SCENARIOS

    return SCENARIOS


def scenarios_for(variant_name: str) -> list[str]:
    """Names of the scenarios written for ``variant_name``."""
    return [name for name, spec in _scenarios().items() if spec.variant == variant_name]


def check_testbench_request(request: TestbenchRequest, variant_name: str) -> None:
    """Refuse an unknown scenario, one written for another variant, or a tick count < 1."""
    scenarios = _scenarios()
    mine = scenarios_for(variant_name)
    valid = (f"scenarios for {variant_name}: {', '.join(mine)}" if mine
             else f"no scenario is written for {variant_name}")  # fmt: skip
    every = ", ".join(f"{name} ({spec.variant})" for name, spec in scenarios.items())
    if request.scenario not in scenarios:
        raise TestbenchError(f"--testbench: unknown scenario '{request.scenario}'; {valid} "
                             f"(all scenarios: {every})")  # fmt: skip
    spec = scenarios[request.scenario]
    if spec.variant != variant_name:
        raise TestbenchError(f"--testbench: scenario '{request.scenario}' is written for variant "
                             f"'{spec.variant}', not '{variant_name}'; {valid}")  # fmt: skip
    if request.ticks < 1:
        raise TestbenchError(f"--testbench-ticks must be at least 1, not {request.ticks}")


def _record(request: TestbenchRequest, variant: Variant, generated_folder: Path):
    """Run the scenario on the composed folder and record its first VDC run's first ticks."""
    try:
        from vdc_compose.sim.recording import record_first_controller

        with record_first_controller(request.ticks) as recording:
            run_python_scenario(request.scenario, variant, generated_folder)
    except ImportError as exc:
        raise TestbenchError(f"the test bench records a simulation, which needs {exc.name or 'the simulator'}: "
                             "pip install 'vdc-compose[sim]'") from None  # fmt: skip
    if recording.recorded == 0:
        raise TestbenchError(f"scenario '{request.scenario}' ran no generated controller to record")
    return recording


def run_python_scenario(name: str, variant: Variant, generated: Path, progress=None, **options):
    """Run scenario ``name`` on the controller composed in ``generated``; the controllers of
    its companion variants (``Scenario.companions``) are composed into the build cache first."""
    from vdc_compose.runtime.build import cache_dir

    spec = _scenarios()[name]
    companions = {key: compose(make(variant), cache_dir() / "generated").target
                  for key, make in spec.companions.items()}  # fmt: skip
    if companions:
        options["companions"] = companions
    return spec.run(generated, variant, progress, **options)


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
    from vdc_compose.sim.scenario_run import companions as scenario_companions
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
    folders = {}
    if kind == "file":  # the controllers a run composes from the variant (the linear baseline)
        folders = {name: compose(other, cache_dir() / "generated").target
                   for name, other in scenario_companions(spec, variant).items()}  # fmt: skip
    token = PLANT_KIND.set(plant)
    start = time.perf_counter()
    try:
        if kind == "file":
            result = run_scenario(spec, variant, generated, progress, companions=folders)
        else:
            result = run_python_scenario(spec.name, variant, generated, progress)
    finally:
        PLANT_KIND.reset(token)
    wall = time.perf_counter() - start
    simulated = sum(trace.time[-1] + trace.time[1] for trace in result.runs.values())
    return SimulationResult(result, float(simulated), wall)


__all__ = ["ComposeResult", "ProofRefuted", "SimulationResult", "TestbenchError", "TestbenchRequest",
           "check_testbench_request", "compose", "derive_variant", "resolve_scenario", "run_python_scenario",
           "scenarios_for", "simulate"]  # fmt: skip
