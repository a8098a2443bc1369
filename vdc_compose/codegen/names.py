"""Every C name and file the emitted folder defines, checked for collisions before rendering.

The loader refuses the names known to be reserved (variant/names.py); this is the exact
check that remains: two subsystems whose kernels come out with the same C name
(``lift_cylinder`` and ``lift_cylinder_adapt`` both define ``..._lift_cylinder_adapt_friction``),
a joint named so that its reference kernel is a glue type (joint ``t`` ->
``<variant>_references_t``), or two signals with one C field (``q.d_lift`` and
``q_d.lift``). Kernel names and CasADi's helper functions are read from the headers just
generated, so the check follows whatever the code generator writes.
"""

from __future__ import annotations

import re

from vdc_compose.derive import Derivation
from vdc_compose.variant.loader import variant_error
from vdc_compose.variant.names import name_fields

# What the glue (<variant>.h/.c and a test bench) defines after "<variant>_"; checked
# against the committed generated folders by tests/test_names.py.
GLUE_IDENTIFIERS = ("params_t", "sensors_t", "references_t", "outputs_t", "buffers_t", "glue_t", "state_t",
                    "default_params", "init", "step", "check_params", "sizeof_state", "sizeof_params", "testbench_t",
                    "testbench_begin", "testbench_tick", "testbench_run", "testbench_ticks",
                    "testbench_signal_name")  # fmt: skip
_DECLARED_FUNCTION = re.compile(r"^[A-Za-z_][\w\s\*]*?\b(\w+)\(", re.M)
_DEFINED_MACRO = re.compile(r"^#define\s+(\w+)", re.M)


def declared_names(header: str, prefix: str) -> set[str]:
    """C names starting with ``<prefix>_`` that a generated header declares or defines."""
    found = set(_DECLARED_FUNCTION.findall(header)) | set(_DEFINED_MACRO.findall(header))
    return {name for name in found if name.startswith(prefix + "_")}


def check_generated_names(derivation: Derivation, layout, headers: dict[str, str], glue_files: set[str],
                          subsystem_files: dict[str, str]) -> None:  # fmt: skip
    """Raise VariantError at the name that makes a generated C name, file or signal field twice.

    ``headers``: owner (a subsystem, or "bench") -> its generated header text;
    ``subsystem_files``: file name -> the subsystem that writes it."""
    prefix, variant = derivation.prefix, derivation.sog.variant
    owner_of: dict[str, str] = {}

    def claim(name: str, owner: str) -> None:
        first = owner_of.setdefault(name, owner)
        if first != owner:
            twice = f"would be defined twice, by {_label(first)} and by {_label(owner)}"
            raise _blame(variant, prefix, name, f"the generated C name '{name}' {twice}")

    for name in GLUE_IDENTIFIERS:
        claim(f"{prefix}_{name}", "glue")
    for owner, header in headers.items():
        for name in sorted(declared_names(header, prefix)):
            claim(name, owner)
    for struct in (*layout.param_structs, *layout.state_structs, *layout.buffer_structs):
        claim(struct.c_type, struct.member)
    for file, owner in subsystem_files.items():
        if file in glue_files:
            twice = f"would be written twice, by {_label(owner)} and by the glue"
            raise _blame(variant, prefix, file, f"the file '{file}' {twice}")
    fields: dict[str, str] = {}
    for signal in (*layout.sensors, *layout.references, *layout.outputs):
        other = fields.setdefault(signal.c_name, signal.name)
        if other != signal.name:
            raise _blame(variant, prefix, signal.name, f"the signals '{other}' and '{signal.name}' would both be the C "
                         f"field '{signal.c_name}' ('.' is written as '_')")  # fmt: skip


def _label(owner: str) -> str:
    return {"glue": "the controller glue", "bench": "the bench's RNEA", "folded": "the folded kernels"}.get(
        owner, f"subsystem '{owner}'"
    )


def _blame(variant, prefix: str, text: str, message: str):
    """The error at the user-given name that ``text`` (a C name, file or signal) is made of:
    the longest name of the variant that appears in it, after the prefix, as a whole
    ``_``/``.``-separated part (the variant's own name when there is none)."""
    if text.startswith(prefix + "_"):
        text = text[len(prefix) + 1 :]
    parts = re.split(r"[_.]", text)
    best = None
    for path, name, what in name_fields(variant):
        if what == "variant":
            continue
        words = name.split("_")
        for i in range(len(parts) - len(words) + 1):
            if parts[i : i + len(words)] == words and (best is None or len(name) > len(best[1])):
                best = (path, name)
    path = best[0] if best is not None else ("name",)
    return variant_error(variant, path, message + "; choose another name")
