"""Prove the virtual-power-flow cancellation of a derivation (pipeline stage 4).

Local: every subsystem's ledger identities are checked against its own generated
kernels (CasADi functions called symbolically): exactly where the residual is a
structural zero or can be made rational (vdc_compose/exact.py, over random prime fields),
otherwise by a floating-point test on random points with a relative tolerance; its
sufficient conditions (gains positive, bounds ordered) on the nominal
parameters. Global: the SOG is a directed tree rooted at the base, every VPF term
appears exactly twice with opposite signs, every actuator port is closed by exactly one
actuator lemma, and boundary cuts are provably zero (thesis eq. 3.1, VDC_NOTES sec. 4).

One module a concern: ``prover`` (the stage), ``context`` (what a kind's ledger may ask),
``decide`` (one identity), ``graph`` (tree and cancellation), ``sampling`` (random points by
input name), ``certificate`` (the result and its text and JSON forms).
"""

from __future__ import annotations

from vdc_compose.prove.certificate import (
    DECISIONS,
    Certificate,
    CutResult,
    IdentityResult,
    certificate_json,
    summary,
)
from vdc_compose.prove.context import LedgerContext
from vdc_compose.prove.decide import SAMPLES
from vdc_compose.prove.graph import check_graph
from vdc_compose.prove.prover import GUARDS_INACTIVE, prove

__all__ = [
    "DECISIONS",
    "GUARDS_INACTIVE",
    "SAMPLES",
    "Certificate",
    "CutResult",
    "IdentityResult",
    "LedgerContext",
    "certificate_json",
    "check_graph",
    "prove",
    "summary",
]
