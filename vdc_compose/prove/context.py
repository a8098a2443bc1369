"""What a kind's ledger function may ask of the derivation: its models and kernels, the SOG's
cuts around a node, the identities several kinds share (cut, projection) and random samplers.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from vdc_compose.derive import Derivation
from vdc_compose.kinds.registry import kind_of_node
from vdc_compose.proof_terms import Identity, Term, call, identity_function, symbols_for
from vdc_compose.prove import sampling
from vdc_compose.sog.graph import SOG, Cut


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

    def projection_identity_of(
        self,
        kernel: ca.Function,
        owner: str,
        group: str,
        output: str,
        lower_name: str,
        upper_name: str,
        aliases: dict | None = None,
    ) -> Identity:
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
    def sampler(
        self,
        free: list[ca.SX],
        owner: str,
        extreme: bool = False,
        adapt: bool = False,
        overrides: dict | None = None,
        aliases: dict | None = None,
    ):
        """Random values for ``free`` symbols, drawn by input name (``sampling.draw``) with the
        owner's nominal parameters (``aliases``: kernel input name -> parameter) and joint range."""
        params = {p.name: np.array(p.default) for p in self.model(owner).params}
        for name, param in (aliases or {}).items():
            params[name] = params[param]
        return sampling.sampler(
            free, params, self.joint_range(owner), self.variant.hydraulics, extreme, adapt, overrides
        )

    # -- graph queries ------------------------------------------------------------------
    def joint_range(self, owner: str) -> tuple[float, float]:
        """The joint limits of the link ``owner`` is, or of the joint it drives; (-1, 1) otherwise."""
        if owner not in {n.name for n in self.sog.nodes}:
            return (-1.0, 1.0)
        node = self.sog.node(owner)
        joint = getattr(node.model, "joint", None)
        if isinstance(joint, str):
            joint = self.sog.link_of_joint(joint).joint
        return (joint.limits.lower, joint.limits.upper) if joint is not None else (-1.0, 1.0)
