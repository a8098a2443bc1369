"""The pipeline end to end: load -> decompose -> derive -> emit -> write (DESIGN.md)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from vdc_compose.codegen.emit import emit, input_hash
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


def _existing_hash(target: Path) -> str | None:
    try:
        return json.loads((target / "manifest.json").read_text())["input_hash"]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def compose(variant_path: str | Path, out_dir: str | Path = "generated", force: bool = False
            ) -> ComposeResult:
    """Write ``out_dir/<variant>/``; skip when its input hash is unchanged."""
    derivation = derive_variant(variant_path)
    target = Path(out_dir) / derivation.prefix
    digest = input_hash(derivation)
    if not force and _existing_hash(target) == digest:
        return ComposeResult(target, False, 0, digest)
    certificate = prove(derivation)
    # A controller kind without a VDC proof (the linear P-V design) is written with a
    # proof.md that says so; a refuted certificate never is.
    if not certificate.proven and not certificate.uncertified:
        raise ProofRefuted(certificate)
    files = emit(derivation, render_certificate(certificate))
    write_folder_atomically(target, files)
    return ComposeResult(target, True, len(files), digest, certificate)
