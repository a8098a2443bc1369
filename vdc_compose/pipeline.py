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


def derive_variant(path: str | Path) -> Derivation:
    return derive(build_sog(load_variant(path)))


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
            testbench: TestbenchRequest | None = None) -> ComposeResult:  # fmt: skip
    """Write ``out_dir/<variant>/``; skip when its input hash is unchanged. With
    ``testbench``, also the C test bench of that scenario (recorded by simulating it)."""
    derivation = derive_variant(variant_path)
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
        # proof.md that says so; a refuted certificate never is.
        if not certificate.proven and not certificate.uncertified:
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


__all__ = ["ComposeResult", "ProofRefuted", "TestbenchError", "TestbenchRequest", "compose", "derive_variant"]
