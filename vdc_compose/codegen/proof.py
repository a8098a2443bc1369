"""``proof.md``: the certificate rendered as Markdown (codegen renders, prove only checks)."""

from __future__ import annotations

import math

from vdc_compose import __version__
from vdc_compose.codegen.emit import _environment
from vdc_compose.prove import DECISIONS, Certificate


def render_certificate(certificate: Certificate, env=None) -> str:
    """The certificate as Markdown (``proof.md``): one line per cut and port, then ledgers."""
    env = env or _environment()
    env.filters["decade"] = _decade
    boundaries = [b for book in certificate.ledgers for b in book.boundary]
    return env.get_template("proof.md.j2").render(
        variant=certificate.variant, status=certificate.status, failures=certificate.failures,
        counts=certificate.counts(), decisions=DECISIONS,
        cuts=certificate.cuts, ledgers=certificate.ledgers, identities=certificate.identities,
        assumptions=certificate.assumptions, boundaries=boundaries, version=__version__,
        uncertified=certificate.uncertified,
    )  # fmt: skip


def _decade(value: float) -> str:
    """``< 1e-15`` style bound of a residual, stable against last-bit differences."""
    if value == 0:
        return "0"
    if not math.isfinite(value):
        return "not finite"
    return f"< 1e{math.floor(math.log10(value)) + 1}"
