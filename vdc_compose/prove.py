"""Prove the virtual-power-flow cancellation of a derivation (pipeline stage 4).

Local: every subsystem's ledger identities are checked against its own generated
kernels (CasADi functions called symbolically): exactly where the residual is a
structural zero or can be made rational (vdc_compose/exact.py, over random prime fields),
otherwise by a floating-point test on random points with a relative tolerance; its
sufficient conditions (gains positive, bounds ordered) on the nominal
parameters. Global: the SOG is a directed tree rooted at the base, every VPF term
appears exactly twice with opposite signs, every actuator port is closed by exactly one
actuator lemma, and boundary cuts are provably zero (thesis eq. 3.1, VDC_NOTES sec. 4).
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from vdc_compose import exact
from vdc_compose.derive import Derivation
from vdc_compose.kinds.registry import BY_NAME, controller_kind, kind_named, kind_of, kind_of_node
from vdc_compose.proof_terms import Identity, Ledger, Term, call, identity_function, requirement_conditions, symbols_for
from vdc_compose.sog.graph import SOG, Cut

SAMPLES = 200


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


class LedgerContext:
    """What a subsystem's ledger function may ask about the derivation and the graph."""

    def __init__(self, derivation: Derivation, sog: SOG):
        self.derivation = derivation
        self.sog = sog
        self.variant = derivation.sog.variant

    def model(self, name: str):
        return self.derivation.subsystem(name)

    def kernel(self, name: str, role: str) -> ca.Function:
        return next(k.function for k in self.model(name).kernels if k.role == role)

    def driven_cut(self, name: str) -> Cut:
        return next(c for c in self.sog.cuts if c.kind == "vcp" and c.driven == name)

    def child_cuts(self, name: str) -> list[Cut]:
        return [c for c in self.sog.cuts if c.kind == "vcp" and c.driving == name]

    def port_cut(self, joint: str) -> Cut | None:
        return next((c for c in self.sog.cuts if c.kind == "port" and c.joint == joint), None)

    def driving_terms(self, cut: Cut) -> list[Term]:
        """The driving side's VPF at ``cut`` rewritten by the cut identity of the driven side's
        kind (a link on an actuated joint: ``-p[cut] + port[joint]``); by default ``-p[cut]``."""
        rewrite = kind_of_node(self.sog.node(cut.driven)).cut_terms
        return rewrite(self, cut) if rewrite is not None else [Term("vpf", cut.name, -1)]

    # -- identities shared by several kinds ------------------------------------------
    def cut_identity(self, cut: Cut) -> Identity:
        """The identity at ``cut``, as the kind of its driven side states it (registry)."""
        return kind_of_node(self.sog.node(cut.driven)).cut_identity(self, cut)

    def projection_identity(self, owner: str, role: str, group: str, output: str) -> Identity:
        """The projected update never leaves [lower, upper], whatever s (Zhu Def. 2.11)."""
        return self.projection_identity_of(self.kernel(owner, role), owner, group, output,
                                           f"{group}_lower", f"{group}_upper")  # fmt: skip

    def projection_identity_of(self, kernel: ca.Function, owner: str, group: str, output: str,
                               lower_name: str, upper_name: str, aliases: dict | None = None) -> Identity:
        """As projection_identity, for any kernel; ``aliases`` maps its input names to the
        owner's parameter names (for the sampler)."""
        sym = symbols_for(kernel, owner)
        out = call(kernel, sym)
        lower, upper = sym[lower_name], sym[upper_name]
        inside = ca.fmax(lower - out[output], 0) + ca.fmax(out[output] - upper, 0)
        free = list(sym.values())
        fn = identity_function(f"{owner}_{group}_projection", free, inside, ca.fabs(upper - lower))
        sampler = self.sampler(free, owner, extreme=True, adapt=True, aliases=aliases)
        return Identity(f"{owner}: projection keeps {group} within its bounds", fn, sampler, tolerance=0.0)

    # -- random samples -----------------------------------------------------------------
    def sampler(self, free: list[ca.SX], owner: str, extreme: bool = False, adapt: bool = False,
                overrides: dict | None = None, aliases: dict | None = None):
        """Random values for ``free`` symbols, drawn by input name (see ``_draw``)."""
        specs = [(_symbol_name(s).split(".", 1)[-1], s.numel()) for s in free]
        owner_params = {p.name: np.array(p.default) for p in self.model(owner).params}
        for name, param in (aliases or {}).items():
            owner_params[name] = owner_params[param]
        limits = self._joint_limits(owner)
        hyd = self.variant.hydraulics
        overrides = overrides or {}

        def draw(rng: np.random.Generator) -> list[np.ndarray]:
            values = {}
            for name, size in specs:
                values[name] = _draw(name, size, rng, owner_params, limits, hyd, extreme, adapt)
            for name, fn in overrides.items():
                if name in values:
                    values[name] = fn(rng, values)
            return [values[name] for name, _ in specs]

        return draw

    def _joint_limits(self, owner: str):
        if owner not in {n.name for n in self.sog.nodes}:
            return (-1.0, 1.0)
        node = self.sog.node(owner)
        joint = getattr(node.model, "joint", None)
        if isinstance(joint, str):
            joint = self.sog.link_of_joint(joint).joint
        return (joint.limits.lower, joint.limits.upper) if joint is not None else (-1.0, 1.0)


def _refutation(result: IdentityResult) -> str:
    if result.witness:
        return f"exact: {result.witness}"
    return f"worst relative residual {result.worst:.3g}"


def _symbol_name(symbol: ca.SX) -> str:
    if symbol.numel() == 1:
        return symbol.name()
    return symbol[0].name().rsplit("_", 1)[0]  # CasADi names vector elements "<name>_<i>"


def _draw(name, size, rng, params, limits, hyd, extreme, adapt) -> np.ndarray:
    """Physically plausible random values, by the name of the kernel input."""
    if name == "adapt" or name.endswith("_adapt"):
        return np.ones(size) if adapt else np.zeros(size)
    if name == "rate_dt" or name.endswith("_rate_dt"):
        return np.full(size, 1e3) if extreme else rng.uniform(1e-3, 1e-2, size)
    if name in params:
        return np.array(params[name], dtype=float).reshape(size)
    if name in ("q", "q_d"):
        lo, hi = limits
        return rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo), size)
    if name in ("p_a", "p_b"):
        return rng.uniform(hyd.tank_pressure + 1.0e6, hyd.supply_pressure - 1.0e6, size)
    if name == "p_s":
        return np.full(size, hyd.supply_pressure)
    if name == "p_t":
        return np.full(size, hyd.tank_pressure)
    if name == "primed":
        return np.ones(size)
    scale = {"tau_r": 1e4, "f_pr_previous": 1e4, "df_pr_previous": 1e4, "F_star_r": 1e3,
             "child_sum": 1e3, "force_error": 1e3}.get(name, 1.0)  # fmt: skip
    if extreme:
        scale *= 1e6
    return rng.uniform(-scale, scale, size)


def _check_identity(identity: Identity, subsystem: str, rng: np.random.Generator) -> IdentityResult:
    if _structurally_zero(identity.function):
        return IdentityResult(subsystem, identity.name, "exact (structural zero)", 0.0, True, "structural")
    samples = [identity.sample(rng) for _ in range(SAMPLES)]
    seed = int(rng.integers(2**62))
    if identity.inexact:
        verdict = exact.Verdict("undecided", reason=identity.inexact)
    else:
        verdict = exact.decide(identity.function, samples, seed=seed)
    if verdict.kind == "structural":
        return IdentityResult(subsystem, identity.name, "exact (structural zero)", 0.0, True, "structural")
    if verdict.kind in ("randomized", "branches"):
        return IdentityResult(subsystem, identity.name, exact.describe(verdict), 0.0, True, verdict.kind,
                              verdict.log2_bound)  # fmt: skip
    if verdict.kind == "refuted":  # the floating-point residual too, for the record
        return IdentityResult(subsystem, identity.name, exact.describe(verdict), _float_test(identity, samples)[0],
                              False, "refuted", witness=verdict.witness)  # fmt: skip
    worst, failing = _float_test(identity, samples)
    if worst > identity.tolerance:
        # refute exactly where possible: an interval enclosure of the residual that excludes 0
        for index in failing[:FAILING_SAMPLES_TRIED]:
            witness = exact.refute_by_intervals(identity.function, samples[index])
            if witness:
                method = f"exact refutation by interval arithmetic at a sample point ({verdict.reason})"
                return IdentityResult(subsystem, identity.name, method, worst, False, "refuted", witness=witness)
    method = (f"floating-point test ({verdict.reason}): randomized, {SAMPLES} points, "
              f"relative tolerance {identity.tolerance:g}")  # fmt: skip
    return IdentityResult(subsystem, identity.name, method, worst, worst <= identity.tolerance, "float",
                          reason=verdict.reason)  # fmt: skip


FAILING_SAMPLES_TRIED = 5


def _float_test(identity: Identity, samples: list[list[np.ndarray]]) -> tuple[float, list[int]]:
    """Worst relative residual over the samples (today's test, kept where no exact one
    applies), and the samples that exceed the tolerance, worst first."""
    stacked = [np.column_stack([np.atleast_1d(sample[i]) for sample in samples])
               for i in range(identity.function.n_in())]  # fmt: skip
    residual, magnitude = identity.function.map(SAMPLES)(*stacked)
    residual, magnitude = np.abs(np.array(residual)), np.abs(np.array(magnitude))
    denominator = np.maximum(magnitude, 1e-300) if identity.tolerance > 0 else np.ones_like(magnitude)
    relative = np.where(np.isfinite(residual), residual / denominator, np.inf).max(axis=0)
    failing = [int(i) for i in np.argsort(-relative, kind="stable") if relative[i] > identity.tolerance]
    return float(relative.max()), failing


def _structurally_zero(function: ca.Function) -> bool:
    """True when CasADi reduces the residual to a structural zero (an exact proof)."""
    residual = function.call(function.sx_in())[0]
    return bool(ca.simplify(residual).is_zero())


def check_graph(sog: SOG) -> list[str]:
    """The SOG must be a directed tree rooted at the base; each port has one driver."""
    failures: list[str] = []
    names = [n.name for n in sog.nodes]
    kinds = {n.name: kind_of_node(n).role for n in sog.nodes}
    bodies = [n for n in names if kinds[n] != "actuator"]
    incoming: dict[str, list[Cut]] = defaultdict(list)
    for cut in sog.cuts:
        if cut.driving not in kinds or cut.driven not in kinds:
            failures.append(f"{cut.name}: dangling cut ({cut.driving} -> {cut.driven})")
            continue
        if cut.kind == "vcp":
            incoming[cut.driven].append(cut)
    for name in bodies:
        count = len(incoming[name])
        if name == sog.root and count:
            failures.append(f"{name}: the root (base) must not be driven by a cut")
        if name != sog.root and count != 1:
            failures.append(f"{name}: driven by {count} cuts; a subsystem of a tree has exactly one")
    # Walk up from every body: reaching the root without revisiting means no loop.
    for name in bodies:
        seen, current = [name], name
        while current != sog.root and incoming[current]:
            current = incoming[current][0].driving
            if current in seen:
                failures.append(f"loop in the SOG: {' -> '.join([*seen[seen.index(current):], current])}")
                break
            seen.append(current)
    ports: dict[str, list[Cut]] = defaultdict(list)
    for cut in sog.cuts:
        if cut.kind == "port":
            ports[cut.name].append(cut)
            if kinds.get(cut.driving) != "actuator":
                failures.append(f"{cut.name}: driven by {cut.driving}, which is not an actuator")
    for name, cuts in ports.items():
        if len(cuts) > 1:
            failures.append(f"{name}: two drivers ({', '.join(c.driving for c in cuts)}); "
                            "a cut has exactly one driving side")  # fmt: skip
    for node in sog.nodes:
        if kinds[node.name] == "actuator" and not any(c.driving == node.name for c in sog.cuts):
            failures.append(f"{node.name}: actuator drives no joint")
    return sorted(set(failures), key=failures.index)


def _check_cancellation(ledgers: list[Ledger], sog: SOG) -> list[CutResult]:
    by_cut: dict[tuple[str, str], list[tuple[str, Term]]] = defaultdict(list)
    for book in ledgers:
        for term in book.terms:
            by_cut[(term.kind, term.cut)].append((book.subsystem, term))
    results = []
    cut_names = {c.name: c for c in sog.cuts}
    expected = [("vpf", c.name) for c in sog.cuts if c.kind == "vcp"]
    expected += [("port", c.name) for c in sog.cuts if c.kind == "port"]
    expected += [key for key in by_cut if key not in expected]
    for kind, name in dict.fromkeys(expected):
        entries = by_cut.get((kind, name), [])
        partners = tuple(f"{s}: {t.label}" for s, t in entries)
        signs = sorted(t.sign for _, t in entries)
        cut = cut_names.get(name, Cut(name, "port" if kind == "port" else "vcp", "?", "?", "?", "?"))
        if signs == [-1, 1]:
            results.append(CutResult(cut, kind, partners, True, "cancels"))
            continue
        if not entries:
            detail = f"{'p' if kind == 'vpf' else 'port'}[{name}] appears in no ledger"
        elif len(entries) == 1:
            closer = "actuator lemma" if kind == "port" else "partner subsystem"
            detail = f"{partners[0]} has no partner: no {closer} closes it"
        else:
            detail = f"appears {len(entries)} times with signs {signs}: {'; '.join(partners)}"
        results.append(CutResult(cut, kind, partners, False, detail))
    return results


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
    kinds = [kind_of_node(node) for node in sog.nodes]
    for node, kind in zip(sog.nodes, kinds):
        book = kind.ledger(ctx, node)
        certificate.ledgers.append(book)
        for identity in book.identities:
            certificate.identities.append(_check_identity(identity, book.subsystem, rng))
    sog_names = {n.name for n in sog.nodes}
    for model in derivation.subsystems:  # reference laws, outside the SOG: conditions, no power terms
        if model.name not in sog_names and model.kind in BY_NAME and kind_named(model.kind).role == "reference":
            book = kind_named(model.kind).ledger(ctx, model)
            certificate.ledgers.append(book)
            for identity in book.identities:
                certificate.identities.append(_check_identity(identity, book.subsystem, rng))
    _add_requirement_conditions(certificate, derivation)
    certificate.cuts = _check_cancellation(certificate.ledgers, sog)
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
