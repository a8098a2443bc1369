"""The prover: each subsystem's ledger checked against its own kernels, then the graph (stage 4)."""

from __future__ import annotations

import time

import numpy as np

from vdc_compose.derive import Derivation
from vdc_compose.kinds.registry import BY_NAME, controller_kind, kind_named, kind_of, kind_of_node
from vdc_compose.proof_terms import Ledger, requirement_conditions
from vdc_compose.prove.certificate import Certificate
from vdc_compose.prove.context import LedgerContext
from vdc_compose.prove.decide import check_identity
from vdc_compose.prove.graph import check_cancellation, check_graph
from vdc_compose.sog.graph import SOG

GUARDS_INACTIVE = (
    "The guards (pressure clamps, stroke margins, Jacobian floor, saturation) are inactive: "
    "the proof holds while no status bit other than 0 is raised"
)


def prove(derivation: Derivation, sog: SOG | None = None, seed: int = 20261214) -> Certificate:
    """Check every ledger and the graph-level cancellation; never raises on a refutation."""
    start = time.perf_counter()
    sog = sog or derivation.sog
    certificate = Certificate(derivation.prefix)
    if derivation.controller != "vdc":
        certificate.uncertified = controller_kind(derivation.controller).uncertified
        return certificate
    certificate.graph_failures = check_graph(sog)
    if certificate.graph_failures:
        certificate.seconds = time.perf_counter() - start
        return certificate
    ctx = LedgerContext(derivation, sog)
    rng = np.random.default_rng(seed)
    plans: dict = {}  # the structure of exact passes, shared by identities with the same instructions
    kinds = [kind_of_node(node) for node in sog.nodes]
    for node, kind in zip(sog.nodes, kinds):
        book = kind.ledger(ctx, node)
        certificate.ledgers.append(book)
        for identity in book.identities:
            certificate.identities.append(check_identity(identity, book.subsystem, rng, plans))
    sog_names = {n.name for n in sog.nodes}
    for model in derivation.subsystems:  # reference laws, outside the SOG: conditions, no power terms
        if model.name not in sog_names and model.kind in BY_NAME and kind_named(model.kind).role == "reference":
            book = kind_named(model.kind).ledger(ctx, model)
            certificate.ledgers.append(book)
            for identity in book.identities:
                certificate.identities.append(check_identity(identity, book.subsystem, rng, plans))
    _add_requirement_conditions(certificate, derivation)
    certificate.cuts = check_cancellation(certificate.ledgers, sog)
    kinds.append(kind_of(sog.variant.reference))
    certificate.assumptions = list(dict.fromkeys(a for kind in kinds for a in kind.assumptions))
    certificate.assumptions.append(GUARDS_INACTIVE)
    certificate.assumptions += list(dict.fromkeys(a for book in certificate.ledgers for a in book.assumptions))
    for kind in dict.fromkeys(kinds):
        if kind.closing_assumptions is not None:
            certificate.assumptions += kind.closing_assumptions(sog.variant)
    certificate.seconds = time.perf_counter() - start
    return certificate


def _add_requirement_conditions(certificate: Certificate, derivation: Derivation) -> None:
    """Every subsystem's parameter requirements (the ones init() enforces) as conditions of
    its ledger: one list for the certificate and the generated init."""
    books = {book.subsystem: book for book in certificate.ledgers}
    for model in derivation.subsystems:
        conditions = requirement_conditions(model)
        if not conditions:
            continue
        if model.name not in books:
            books[model.name] = Ledger(model.name, model.kind)
            certificate.ledgers.append(books[model.name])
        books[model.name].conditions += conditions
