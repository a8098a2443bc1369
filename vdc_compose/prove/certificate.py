"""The certificate: what was checked, how each identity was decided, and its text and JSON forms."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vdc_compose.proof_terms import Ledger
from vdc_compose.sog.graph import Cut


@dataclass(frozen=True)
class IdentityResult:
    subsystem: str
    name: str
    method: str
    worst: float
    passed: bool
    decision: str = "float"  # structural | randomized | branches | refuted | float (see DECISIONS)
    log2_bound: float | None = None  # exact randomized: log2 of P(a false identity reads "holds")
    witness: str = ""  # exact refutation: the nonzero residual value
    reason: str = ""  # floating-point test: why no exact decision applies


DECISIONS = {"structural": "exact structural zero", "randomized": "exact randomized",
             "branches": "exact randomized per branch", "refuted": "exact refutation",
             "float": "floating-point test"}  # fmt: skip


@dataclass(frozen=True)
class CutResult:
    cut: Cut
    kind: str
    partners: tuple[str, ...]  # "subsystem: +p[cut]"
    passed: bool
    detail: str


@dataclass
class Certificate:
    variant: str
    ledgers: list[Ledger] = field(default_factory=list)
    identities: list[IdentityResult] = field(default_factory=list)
    cuts: list[CutResult] = field(default_factory=list)
    graph_failures: list[str] = field(default_factory=list)
    assumptions: list[str] = field(default_factory=list)
    seconds: float = 0.0
    uncertified: str = ""  # why no certificate exists (a controller kind without a VDC proof)

    @property
    def failures(self) -> list[str]:
        out = [self.uncertified] if self.uncertified else []
        out += list(self.graph_failures)
        out += [f"{r.subsystem}: identity refuted: {r.name} ({_refutation(r)})"
                for r in self.identities if not r.passed]  # fmt: skip
        out += [f"{b.subsystem}: condition fails: {c.name}: {c.detail}"
                for b in self.ledgers for c in b.conditions if not c.holds]  # fmt: skip
        out += [f"{c.cut.name}: {c.detail}" for c in self.cuts if not c.passed]
        return out

    @property
    def refuted(self) -> bool:
        """An identity, condition, cut or the graph failed: compose writes no code."""
        return bool(self.failures) and not self.uncertified

    @property
    def proven(self) -> bool:
        """Nothing failed and every identity was decided exactly (no floating-point test)."""
        return not self.failures and not self.float_tests

    @property
    def float_tests(self) -> list[IdentityResult]:
        return [r for r in self.identities if r.decision == "float"]

    @property
    def status(self) -> str:
        """PROVEN, CHECKED (holds, some identity only by a floating-point test), REFUTED or NONE."""
        if self.uncertified:
            return "NONE"
        if self.failures:
            return "REFUTED"
        return "CHECKED" if self.float_tests else "PROVEN"

    def counts(self) -> dict[str, int]:
        """How many identities each decision kind settled."""
        return {kind: sum(1 for r in self.identities if r.decision == kind) for kind in DECISIONS}


def _refutation(result: IdentityResult) -> str:
    if result.witness:
        return f"exact: {result.witness}"
    return f"worst relative residual {result.worst:.3g}"


def summary(certificate: Certificate) -> str:
    """Short text for the terminal."""
    if certificate.uncertified:
        return f"{certificate.variant}: NOT CERTIFIED: {certificate.uncertified}"
    counts = certificate.counts()
    exact_count = len(certificate.identities) - counts["float"]
    lines = [f"{certificate.variant}: {certificate.status} "
             f"({len(certificate.identities)} identities, {exact_count} decided exactly, "
             f"{sum(len(b.conditions) for b in certificate.ledgers)} conditions, "
             f"{len(certificate.cuts)} cuts and ports, {certificate.seconds:.2f} s)"]  # fmt: skip
    for c in certificate.cuts:
        lines.append(f"  {c.cut.name:14} {' | '.join(c.partners):60} {c.detail}")
    for r in certificate.float_tests:
        lines.append(f"  floating-point test only: {r.subsystem}: {r.name} ({r.reason})")
    for failure in certificate.failures:
        lines.append(f"  FAILED: {failure}")
    return "\n".join(lines)


def certificate_json(certificate: Certificate) -> dict:
    """The certificate as plain data (``prove --json``): status, counts, one entry per identity."""
    return {
        "variant": certificate.variant,
        "status": certificate.status.lower(),
        "proven": certificate.proven,
        "refuted": certificate.refuted,
        "uncertified": certificate.uncertified or None,
        "counts": certificate.counts(),
        "identities": [
            {"subsystem": r.subsystem, "name": r.name, "decision": r.decision, "holds": r.passed,
             "method": r.method, "log2_false_holds_bound": r.log2_bound,
             "worst_relative_residual": r.worst if r.decision == "float" and math.isfinite(r.worst) else None,
             "witness": r.witness or None, "reason": r.reason or None}
            for r in certificate.identities
        ],
        "conditions": [{"subsystem": b.subsystem, "name": c.name, "holds": c.holds, "detail": c.detail}
                       for b in certificate.ledgers for c in b.conditions],
        "cuts": [{"cut": c.cut.name, "kind": c.kind, "partners": list(c.partners), "passed": c.passed,
                  "detail": c.detail} for c in certificate.cuts],
        "failures": certificate.failures,
        "seconds": round(certificate.seconds, 3),
    }  # fmt: skip
