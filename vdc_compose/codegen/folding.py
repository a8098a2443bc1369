"""Kernels specialised to their position in the plan: arguments that are constant there folded in.

A kernel's code is generic over where its subsystem sits. In some positions an argument
is the same constant on every tick: the root link of a fixed base receives the base's
zero twists (V, V_r and dV_r), a leaf link's sum of child forces stays zero. There the step
runs a copy of the kernel with those constants substituted, which CasADi simplifies
(the flagship's root forward kernel: 475 operations -> 126). The kernel of each
subsystem's own file is untouched (modularity: same text in every variant); the folded
copies live in the glue's ``<prefix>_folded.c``, and the step is compared with the plan
run in CasADi with the generic kernels (tests/test_step_matches_plan.py).
"""

from __future__ import annotations

import dataclasses

import casadi as ca

from vdc_compose.derive import Accumulate, Derivation
from vdc_compose.kinds.model import Copy, Kernel

FOLDED_SUFFIX = "_folded"


@dataclasses.dataclass(frozen=True)
class Folded:
    """One folded kernel: its function, the generic kernel it specialises, and which
    arguments (by name) were fixed to which constant values."""

    function: ca.Function
    generic: str
    constants: dict[str, list[float]]


def fold_plan(derivation: Derivation) -> tuple[tuple, list[Folded]]:
    """The plan with every kernel that reads a constant buffer replaced by its folded copy."""
    written = set()
    for step in derivation.plan:
        if isinstance(step, Kernel):
            written.update((r.owner, r.field) for r in step.results)
        else:
            written.add((step.target.owner, step.target.field))
    constants: dict[tuple[str, str], ca.DM] = {}
    for step in derivation.plan:  # buffers nothing writes are zero on every tick (the glue clears them)
        refs = step.args if isinstance(step, Kernel) else (step.source,)
        for ref in refs:
            if ref.source == "buffer" and (ref.owner, ref.field) not in written:
                constants[(ref.owner, ref.field)] = ca.DM.zeros(ref.size)
    plan, folded = [], []
    for step in derivation.plan:
        if isinstance(step, Kernel):
            step = _folded_step(step, constants, folded)
            for ref, value in zip(step.results, _constant_results(step)):
                key = (ref.owner, ref.field)
                if value is not None and ref.source == "buffer":
                    constants[key] = value
                else:
                    constants.pop(key, None)
        elif isinstance(step, (Accumulate, Copy)):
            constants.pop((step.target.owner, step.target.field), None)
        plan.append(step)
    return tuple(plan), folded


def _folded_step(step: Kernel, constants: dict, folded: list[Folded]) -> Kernel:
    f = step.function
    fixed = {i: constants[(a.owner, a.field)] for i, a in enumerate(step.args)
             if a.source == "buffer" and (a.owner, a.field) in constants}  # fmt: skip
    if not fixed:
        return step
    inputs = f.sx_in()
    values = [ca.reshape(ca.SX(fixed[i]), x.shape) if i in fixed else x for i, x in enumerate(inputs)]
    function = ca.Function(f.name() + FOLDED_SUFFIX, inputs, f.call(values), f.name_in(), f.name_out())
    folded.append(Folded(function, f.name(), {f.name_in(i): [float(v) for v in fixed[i].full().ravel()]
                                              for i in sorted(fixed)}))  # fmt: skip
    return dataclasses.replace(step, function=function)


def _constant_results(step: Kernel) -> list[ca.DM | None]:
    """Each result's value when it depends on no argument (a fixed base's twists), else None."""
    if step.enabled_by is not None:  # switched: the buffer holds either of two values
        return [None] * len(step.results)
    f = step.function
    outputs = f.call(f.sx_in())
    return [ca.DM(ca.evalf(out)) if out.is_constant() else None for out in outputs]
