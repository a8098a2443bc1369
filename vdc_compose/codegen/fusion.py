"""A forward kernel and the adaptation kernel that reads its results, fused for the ticks
the adaptation runs.

A link's adapt kernel rebuilds from ``V``, ``V_r``, ``dV_r`` and ``g_up`` the 6x13 regressor
its forward kernel has just formed. When the group adapts, the step runs one fused copy
of both (CasADi forms the regressor once and shares it); when it does not, the plain
forward kernel as before, so the step without adaptation does not pay for it. Like the
folded kernels, the fused copies live in the glue's ``<prefix>_folded.c``; each
subsystem's own file keeps both kernels unchanged (modularity), and the fused one is
compared with the two it replaces (tests/test_fusion.py).
"""

from __future__ import annotations

import dataclasses

import casadi as ca

from vdc_compose.kinds.model import Kernel

FUSED_SUFFIX = "_adapting"


@dataclasses.dataclass(frozen=True)
class Alternative:
    """Run ``adapting`` when its switch is set, ``plain`` otherwise (one plan step)."""

    adapting: Kernel
    plain: Kernel


@dataclasses.dataclass(frozen=True)
class Fused:
    """One fused kernel and the names of the two kernels it computes."""

    function: ca.Function
    kernels: tuple[str, str]


def _writes(step) -> set[tuple[str, str]]:
    if isinstance(step, Kernel):
        return {(r.owner, r.field) for r in step.results}
    return {(step.target.owner, step.target.field)}


def _reads(step) -> set[tuple[str, str]]:
    refs = step.args if isinstance(step, Kernel) else (step.source, step.target)
    return {(r.owner, r.field) for r in refs if r.source == "buffer"}


def fuse_adaptation(plan: tuple) -> tuple[tuple, list[Fused]]:
    """The plan with each switched kernel that reads only one earlier kernel's results
    (and parameters) fused into that kernel's place as an Alternative."""
    steps = list(plan)
    fused: list[Fused] = []
    for index in range(len(steps)):
        adapt = steps[index]
        if not isinstance(adapt, Kernel) or adapt.enabled_by is None:
            continue
        source = _source_kernel(steps, index)
        if source is None:
            continue
        position = steps.index(source)
        function = _fused_function(source, adapt)
        args = source.args + tuple(a for a in adapt.args if not _from(a, source))
        kernel = Kernel(f"{source.role}+{adapt.role}", function, args, source.results + adapt.results,
                        adapt.enabled_by, adapt.otherwise)  # fmt: skip
        steps[position] = Alternative(kernel, source)
        steps[index] = None
        fused.append(Fused(function, (source.function.name(), adapt.function.name())))
    return tuple(s for s in steps if s is not None), fused


def _from(ref, source: Kernel) -> bool:
    return ref in source.args or (ref.source == "buffer" and ref in source.results)


def _source_kernel(steps: list, index: int) -> Kernel | None:
    """The unswitched kernel whose results are all the buffers ``steps[index]`` reads, if no
    step in between touches them or the switched kernel's results."""
    adapt = steps[index]
    buffers = {(a.owner, a.field) for a in adapt.args if a.source == "buffer"}
    if not buffers:
        return None
    outputs = {(r.owner, r.field) for r in adapt.results}
    for position in range(index - 1, -1, -1):
        step = steps[position]
        if step is None:
            continue  # a kernel fused already
        if isinstance(step, Kernel) and step.enabled_by is None and buffers <= _writes(step):
            if any(a.source == "buffer" and a not in step.results for a in adapt.args):
                return None  # a buffer argument of another size or shape
            return step
        if isinstance(step, Alternative):
            step = step.adapting  # it writes (and reads) all the plain kernel does, and more
        if (_writes(step) & (buffers | outputs)) or (_reads(step) & outputs):
            return None
    return None


def _fused_function(source: Kernel, adapt: Kernel) -> ca.Function:
    f, a = source.function, adapt.function
    inputs = f.sx_in()
    results = f.call(inputs)
    names_in = list(f.name_in())
    values = []
    for i, ref in enumerate(adapt.args):
        if ref.source == "buffer" and ref in source.results:
            values.append(ca.reshape(results[source.results.index(ref)], a.size_in(i)))
        elif ref in source.args:
            values.append(ca.reshape(inputs[source.args.index(ref)], a.size_in(i)))
        else:
            symbol = ca.SX.sym(a.name_in(i), a.sparsity_in(i))
            inputs.append(symbol)
            names_in.append(a.name_in(i) if a.name_in(i) not in names_in else f"adapt_{a.name_in(i)}")
            values.append(symbol)
    outputs = results + a.call(values)
    names_out = list(f.name_out()) + [n if n not in f.name_out() else f"adapt_{n}" for n in a.name_out()]
    return ca.Function(f.name() + FUSED_SUFFIX, inputs, outputs, names_in, names_out)
