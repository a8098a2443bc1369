"""Sizes in bytes of the generated structs, laid out by the host C ABI (ctypes).

The structures mirror templates/controller.h.j2 field by field; the CasADi work arrays
are members of the state struct (``arg`` and ``res``: one slice per kernel call, set up by
bind_tables; ``iw`` and ``w``: sized by the largest kernel's ``sz_*``), so every instance
reserves them statically and no kernel needs a work array on the stack.
"""

from __future__ import annotations

import ctypes
import platform

from vdc_compose.codegen.layout import CLayout, Struct

REALS = {"double": ctypes.c_double, "float": ctypes.c_float}


def _struct(name: str, members: list[tuple[str, object]]):
    return type(name, (ctypes.Structure,), {"_fields_": members})


def _fields(struct: Struct, real) -> list[tuple[str, object]]:
    return [(f.name, real * f.size if f.size > 1 else real) for f in struct.fields]


def work_arrays(layout: CLayout, real) -> list[tuple[str, object]]:
    """The state's CasADi work arrays, as controller.h.j2 declares them."""
    return [
        ("arg", ctypes.c_void_p * layout.sz_arg),
        ("res", ctypes.c_void_p * layout.sz_res),
        ("iw", ctypes.c_int * max(layout.sz_iw, 1)),
        ("w", real * max(layout.sz_w, 1)),
    ]


def struct_sizes(layout: CLayout, precision: str) -> dict:
    """``{"params", "state", "sensors", "references", "outputs", "casadi_work"}`` in bytes."""
    real = REALS[precision]
    params = _struct("params", [(s.member, _struct(s.c_type, _fields(s, real))) for s in layout.param_structs])
    signals = {kind: [(s.c_name, real) for s in getattr(layout, kind)] for kind in ("sensors", "references")}
    outputs = _struct("outputs", [(s.c_name, real) for s in layout.outputs] + [("status", ctypes.c_uint32)])
    buffers = _struct("buffers", [(s.member, _struct(s.c_type, _fields(s, real))) for s in layout.buffer_structs])
    work = work_arrays(layout, real)
    state = _struct("state", [
        ("initialized", ctypes.c_uint32), ("primed", real),
        *[(s.member, _struct(s.c_type, _fields(s, real))) for s in layout.state_structs],
        ("buffers", buffers), ("glue", _struct("glue", [
            ("bound_state", ctypes.c_void_p), ("bound_params", ctypes.c_void_p),
            ("sensors", _struct("sensors", signals["sensors"])),
            ("references", _struct("references", signals["references"])),
            ("adapting", ctypes.c_ubyte * max(len(layout.adapt_switches), 1))])),
        *work,
    ])  # fmt: skip
    work_bytes = {name: ctypes.sizeof(ctype) for name, ctype in work}
    return {
        "params": ctypes.sizeof(params),
        "state": ctypes.sizeof(state),
        "sensors": ctypes.sizeof(_struct("sensors", signals["sensors"])),
        "references": ctypes.sizeof(_struct("references", signals["references"])),
        "outputs": ctypes.sizeof(outputs),
        "casadi_work": {**work_bytes, "total": sum(work_bytes.values())},
    }


def abi() -> str:
    """The ABI the sizes are for (the host's: sizes of pointers differ on 32-bit targets)."""
    return f"{platform.machine() or 'host'}, {8 * ctypes.sizeof(ctypes.c_void_p)}-bit pointers"
