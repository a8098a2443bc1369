"""Sine and cosine of a joint angle computed once per step, and those of a mounting angle
once per parameter change.

A triangle cylinder's kernel computes ``sin(q + phi0)`` and ``cos(q + phi0)`` of its joint
angle ``q``, whose link kernel has already written ``cos q`` and ``sin q`` (the joint
rotation). Where the plan has both, the step runs a copy of the cylinder kernel that reads
them and ``sin phi0``, ``cos phi0`` from a cache, by the angle-sum identities: no ``sincos``
call left in it. The cache (``<parameter>_trig = {phi0, sin phi0, cos phi0}`` in the
subsystem's buffers) is filled by ``init`` and refreshed by the step whenever the parameter
differs from the value it was made for (one compare per tick; a NaN never compares equal,
so it reaches the kernel as before). Like the folded kernels, the copies live in the
glue's ``<prefix>_folded.c``; each subsystem's own file is unchanged (modularity).
"""

from __future__ import annotations

import dataclasses

import casadi as ca

from vdc_compose.kinds.model import Kernel, Ref

SHARED_SUFFIX = "_shared_trig"


@dataclasses.dataclass(frozen=True)
class TrigCache:
    """``buffer = {value, sin value, cos value}`` of the scalar parameter ``parameter``."""

    buffer: Ref
    parameter: Ref


@dataclasses.dataclass(frozen=True)
class SharedTrig:
    """A kernel copy that reads the joint's sine and cosine instead of computing them."""

    function: ca.Function
    generic: str
    joint_trig: str  # the buffer it reads them from, owner.field


def share_trigonometry(plan: tuple) -> tuple[tuple, list[SharedTrig], list[TrigCache]]:
    """The plan with each kernel that takes sin/cos of (an angle another kernel wrote the
    sin/cos of) + (a parameter) replaced by its copy reading both; the caches it needs."""
    sources: dict[Ref, tuple[Ref, int, int]] = {}  # angle -> (buffer, index of cos, of sin)
    steps, shared, caches = [], [], []
    for step in plan:
        if isinstance(step, Kernel) and step.enabled_by is None:
            replaced = _shared_copy(step, sources, caches)
            if replaced is not None:
                shared.append(SharedTrig(replaced.function, step.function.name(),
                                         f"{replaced.args[-2].owner}.{replaced.args[-2].field}"))  # fmt: skip
                step = replaced
            sources.update(_trig_outputs(step))
        steps.append(step)
    return tuple(steps), shared, caches


def _trig_outputs(step: Kernel) -> dict[Ref, tuple[Ref, int, int]]:
    """Angle argument -> (result buffer, element holding its cos, element holding its sin)."""
    f = step.function
    inputs = f.sx_in()
    outputs = f.call(inputs)
    found: dict[Ref, dict[str, tuple[Ref, int]]] = {}
    for ref, out in zip(step.results, outputs):
        if ref.source != "buffer":
            continue
        for k in range(out.nnz()):
            element = out.nz[k]
            if element.op() not in (ca.OP_COS, ca.OP_SIN) or not element.dep(0).is_symbolic():
                continue
            for arg, symbol in zip(step.args, inputs):
                if symbol.numel() == 1 and ca.is_equal(element.dep(0), symbol):
                    kind = "cos" if element.op() == ca.OP_COS else "sin"
                    found.setdefault(arg, {}).setdefault(kind, (ref, k))
    return {arg: (kinds["cos"][0], kinds["cos"][1], kinds["sin"][1]) for arg, kinds in found.items()
            if "cos" in kinds and "sin" in kinds and kinds["cos"][0] == kinds["sin"][0]}  # fmt: skip


def _shared_copy(step: Kernel, sources: dict, caches: list[TrigCache]) -> Kernel | None:
    """The kernel re-evaluated with sin/cos(q + phi) expanded, or None if it has none."""
    f = step.function
    inputs = f.sx_in()
    scalar = {i for i, x in enumerate(inputs) if x.numel() == 1}
    angles = [i for i in scalar if step.args[i] in sources]
    params = [i for i in scalar if step.args[i].source == "param"]
    if not angles or not params:
        return None
    work: dict[int, ca.SX] = {}
    origin: dict[int, tuple[int, int]] = {}  # work index -> (angle input, parameter input) it sums
    extra: dict[tuple[int, int], tuple[ca.SX, ca.SX]] = {}  # (angle, parameter) -> (joint trig, cache)
    outputs = [ca.SX.zeros(f.sparsity_out(i)) for i in range(f.n_out())]
    for k in range(f.n_instructions()):
        op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            work[outs[0]] = inputs[ins[0]].nz[ins[1]]
            origin.pop(outs[0], None)
            origin[outs[0]] = (ins[0], -1)
            continue
        if op == ca.OP_OUTPUT:
            outputs[outs[0]].nz[outs[1]] = work[ins[0]]
            continue
        if op == ca.OP_CONST:
            work[outs[0]] = ca.SX(f.instruction_constant(k))
            origin.pop(outs[0], None)
            continue
        value = None
        if op == ca.OP_ADD:
            a, b = (origin.get(i, (None, 0)) for i in ins)
            pair = None
            if a[0] in angles and b[0] in params and b[1] == -1 and a[1] == -1:
                pair = (a[0], b[0])
            elif b[0] in angles and a[0] in params and a[1] == -1 and b[1] == -1:
                pair = (b[0], a[0])
            result = ca.SX.binary(op, work[ins[0]], work[ins[1]])
            work[outs[0]] = result
            origin.pop(outs[0], None)
            if pair is not None:
                origin[outs[0]] = (pair, -2)  # a sum q + phi
            continue
        if op in (ca.OP_SIN, ca.OP_COS) and origin.get(ins[0], (None, 0))[1] == -2:
            angle, param = origin[ins[0]][0]
            if (angle, param) not in extra:
                buffer = sources[step.args[angle]][0]
                extra[(angle, param)] = (ca.SX.sym("joint_trig", buffer.size), ca.SX.sym("parameter_trig", 3))
            joint, cache = extra[(angle, param)]
            _, cos_at, sin_at = sources[step.args[angle]]
            cq, sq, sp, cp = joint[cos_at], joint[sin_at], cache[1], cache[2]
            value = sq * cp + cq * sp if op == ca.OP_SIN else cq * cp - sq * sp  # angle sums
        elif len(ins) == 1:
            value = ca.SX.unary(op, work[ins[0]])
        elif len(ins) == 2:
            value = ca.SX.binary(op, work[ins[0]], work[ins[1]])
        else:
            return None  # an operation this rewrite does not know
        work[outs[0]] = value
        origin.pop(outs[0], None)
    if not extra:
        return None
    if len(extra) > 1:
        return None  # one angle and one parameter per kernel (the triangle cylinder); keep it simple
    (((angle, param), (joint, cache)),) = extra.items()
    buffer = sources[step.args[angle]][0]
    parameter = step.args[param]
    cache_ref = Ref("buffer", parameter.owner, f"{parameter.field}_trig", 3)
    if all(c.buffer != cache_ref for c in caches):
        caches.append(TrigCache(cache_ref, parameter))
    function = ca.Function(f.name() + SHARED_SUFFIX, [*inputs, joint, cache], outputs,
                           [*f.name_in(), "joint_trig", f"{f.name_in(param)}_trig"], f.name_out())  # fmt: skip
    return dataclasses.replace(step, function=function, args=(*step.args, buffer, cache_ref))
