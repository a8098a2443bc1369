"""Deciding one identity: exactly (structural zero, randomized over prime fields, per branch,
refutation by intervals) where it can be, else by a floating-point test on random points.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from vdc_compose import exact
from vdc_compose.proof_terms import Identity
from vdc_compose.prove.certificate import IdentityResult
from vdc_compose.prove.sampling import Sampler

SAMPLES = 200


def check_identity(identity: Identity, subsystem: str, rng: np.random.Generator,
                   plans: dict | None = None) -> IdentityResult:  # fmt: skip
    """Decide one identity; ``plans`` is shared by the identities of one proof (exact.decide)."""
    if _structurally_zero(identity.function):
        return IdentityResult(subsystem, identity.name, "exact (structural zero)", 0.0, True, "structural")
    samples = _samples(identity, rng)
    seed = int(rng.integers(2**62))
    if identity.inexact:
        verdict = exact.Verdict("undecided", reason=identity.inexact)
    else:
        verdict = exact.decide_at(identity.function, samples, seed=seed, plans=plans)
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
            witness = exact.refute_by_intervals(identity.function, _sample(identity.function, samples, index))
            if witness:
                method = f"exact refutation by interval arithmetic at a sample point ({verdict.reason})"
                return IdentityResult(subsystem, identity.name, method, worst, False, "refuted", witness=witness)
    method = (f"floating-point test ({verdict.reason}): randomized, {SAMPLES} points, "
              f"relative tolerance {identity.tolerance:g}")  # fmt: skip
    return IdentityResult(subsystem, identity.name, method, worst, worst <= identity.tolerance, "float",
                          reason=verdict.reason)  # fmt: skip


FAILING_SAMPLES_TRIED = 5


def _samples(identity: Identity, rng: np.random.Generator) -> np.ndarray:
    """SAMPLES random points, one column each (input elements, inputs concatenated, x samples)."""
    if isinstance(identity.sample, Sampler):
        return identity.sample.matrix(rng, SAMPLES)
    samples = [identity.sample(rng) for _ in range(SAMPLES)]
    return np.vstack([np.column_stack([np.ravel(np.asarray(sample[i], dtype=float)) for sample in samples])
                      for i in range(identity.function.n_in())])  # fmt: skip


def _inputs(function: ca.Function, samples: np.ndarray) -> list[np.ndarray]:
    """The sample matrix cut into one block of rows per input of ``function``."""
    offsets = np.cumsum([0] + [function.numel_in(i) for i in range(function.n_in())])
    return [samples[offsets[i] : offsets[i + 1]] for i in range(function.n_in())]


def _sample(function: ca.Function, samples: np.ndarray, index: int) -> list[np.ndarray]:
    """Sample ``index`` as one array per input."""
    return [block[:, index] for block in _inputs(function, samples)]


def _float_test(identity: Identity, samples: np.ndarray) -> tuple[float, list[int]]:
    """Worst relative residual over the samples (today's test, kept where no exact one
    applies), and the samples that exceed the tolerance, worst first."""
    stacked = _inputs(identity.function, samples)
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
