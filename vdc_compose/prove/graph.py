"""The global checks: the SOG is a tree rooted at the base, and every VPF and port term cancels."""

from __future__ import annotations

from collections import defaultdict

from vdc_compose.kinds.registry import kind_of_node
from vdc_compose.proof_terms import Ledger, Term
from vdc_compose.prove.certificate import CutResult
from vdc_compose.sog.graph import SOG, Cut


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
                failures.append(f"loop in the SOG: {' -> '.join([*seen[seen.index(current) :], current])}")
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


def check_cancellation(ledgers: list[Ledger], sog: SOG) -> list[CutResult]:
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
