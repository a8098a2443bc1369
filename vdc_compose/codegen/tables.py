"""The glue's set-up work as constant tables: kernel pointers (``bind_tables``) and init's
parameter checks (``check_params``), one row each, read by one short loop.

Written out, the chain of 24 links had about 4 300 pointer stores and 2 000 inlined check
loops in two functions, which gcc -O2 took most of the glue's 34 s of CPU to compile;
the tables hold the same pointers and the same checks in the same order (the first
failing check still returns its code), as byte offsets (``offsetof``) into the state or
the parameters. Neither runs on the 1 kHz path: ``bind_tables`` when the state or the
parameters have moved, ``check_params`` in ``init``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from vdc_compose.codegen.layout import Call

# the pointer expressions layout.py writes: ``&s->a.b``, ``s->a.b`` (an array), ``&p->a.b[2]``
_POINTER = re.compile(r"^(?P<address>&?)(?P<base>[sp])->(?P<member>\w+(?:\.\w+|\[\d+\])*)$")
_WHOLE = re.compile(r"^\(const VDC_REAL \*\)(?P<base>[sp])$")
_CHECK = re.compile(r"^(?P<test>\w+)\((?P<args>[^()]*)\)$")
# init's check helpers (controller.c.j2) and the pointer arguments each reads before its count
CHECK_TESTS = {"all_finite": 1, "all_positive": 1, "all_nonnegative": 1, "all_switches": 1, "all_signs": 1,
               "all_poles": 1, "is_rotation": 1, "bounds_ordered": 2, "all_within": 3}  # fmt: skip
ROTATION_SIZE = 9
CHECK_WIDTH = max(CHECK_TESTS.values())
# how check_holds (controller.c.j2) calls each helper on the row's pointers x[] and count
CHECK_CALLS = {test: f"{test}({', '.join(f'x[{i}]' for i in range(n))}"
               + (")" if test == "is_rotation" else ", check->count)") for test, n in CHECK_TESTS.items()}  # fmt: skip


@dataclass(frozen=True)
class Binding:
    slot: int  # index into s->arg or s->res
    member: str  # member designator in the state or parameter struct (offsetof)


@dataclass(frozen=True)
class BindingGroup:
    comment: str  # the kernel call these pointers belong to
    arg_in_params: tuple[Binding, ...]
    arg_in_state: tuple[Binding, ...]
    res_in_state: tuple[Binding, ...]


@dataclass(frozen=True)
class CheckRow:
    test: str  # a CHECK_TESTS helper
    code: int  # init's return value when it fails
    members: tuple[str, ...]  # parameter members it reads (offsetof), values first
    count: int


def _member(pointer: str) -> tuple[str, str]:
    """``(base, member)``; member ``""`` for a whole struct read as packed values (the
    fused mode's parameters, codegen/fused_step.py: offset 0)."""
    whole = _WHOLE.match(pointer)
    if whole is not None:
        return whole["base"], ""
    match = _POINTER.match(pointer)
    if match is None:
        raise ValueError(f"unexpected pointer expression in the glue: {pointer!r}")
    return match["base"], match["member"]


def binding_groups(steps: list) -> list[BindingGroup]:
    """The pointers bind_tables sets (every argument but the dynamic ones, every result), per call."""
    groups = []
    for step in steps:
        if not isinstance(step, Call):
            continue
        arg_in_params, arg_in_state, res_in_state = [], [], []
        for index, (pointer, dynamic) in enumerate(zip(step.args, step.dynamic, strict=True)):
            if dynamic:
                continue  # set by the step on every tick (a live switch selects it)
            base, member = _member(pointer)
            (arg_in_params if base == "p" else arg_in_state).append(Binding(step.arg_offset + index, member))
        for index, pointer in enumerate(step.results):
            base, member = _member(pointer)
            if base != "s":
                raise ValueError(f"a kernel result points outside the state: {pointer!r}")
            res_in_state.append(Binding(step.res_offset + index, member))
        groups.append(BindingGroup(step.comment, tuple(arg_in_params), tuple(arg_in_state), tuple(res_in_state)))
    return groups


def check_rows(init_checks: list[tuple[str, int]]) -> list[CheckRow]:
    """init's checks (layout.py's C tests, in order) as table rows."""
    rows = []
    for test, code in init_checks:
        match = _CHECK.match(test)
        if match is None or match["test"] not in CHECK_TESTS:
            raise ValueError(f"unexpected parameter check in the glue: {test!r}")
        args = [a.strip() for a in match["args"].split(",")]
        pointers = CHECK_TESTS[match["test"]]
        count = ROTATION_SIZE if match["test"] == "is_rotation" else int(args[pointers])
        if len(args) != pointers + (match["test"] != "is_rotation"):
            raise ValueError(f"unexpected parameter check in the glue: {test!r}")
        members = []
        for pointer in args[:pointers]:
            base, member = _member(pointer)
            if base != "p":
                raise ValueError(f"a parameter check reads outside the parameters: {test!r}")
            members.append(member)
        rows.append(CheckRow(match["test"], code, tuple(members), count))
    return rows


def template_context(steps: list, init_checks: list[tuple[str, int]]) -> dict:
    """What controller.c.j2 renders the two tables from."""
    groups = binding_groups(steps)
    bindings: dict = {}
    for table in ("arg_in_params", "arg_in_state", "res_in_state"):
        bindings[table] = [b for g in groups for b in getattr(g, table)]
        bindings[table + "_groups"] = [(g.comment, getattr(g, table)) for g in groups if getattr(g, table)]
    rows = check_rows(init_checks)
    if any(r.code > 255 or r.count > 65535 for r in rows):
        raise ValueError("a parameter check's code or size does not fit the check table")
    used = {r.test for r in rows}
    return {"bindings": bindings, "check_rows": rows, "check_tests": [t for t in CHECK_TESTS if t in used],
            "check_calls": CHECK_CALLS, "check_width": CHECK_WIDTH}  # fmt: skip
