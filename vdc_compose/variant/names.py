"""Names a variant may not use: they would break or shadow something in the generated folder.

A name becomes a C struct member (``p->lift_boom``), part of C identifiers and file names
(``<variant>_<subsystem>.c``), and the variant's name the header and the Python module
(``<variant>.h``, ``<variant>.py``). Checked right after the schema, so every command
refuses them with the file, line and field; the exact test of every generated C name
against every other one runs when the code is emitted (codegen/names.py).
"""

from __future__ import annotations

import keyword

from vdc_compose.kinds.model import REFERENCES_SUBSYSTEM
from vdc_compose.kinds.protocol import EntryError
from vdc_compose.kinds.registry import kind_of
from vdc_compose.variant.format import Variant

# C99 and C11 keywords (C23's lower-case ones too) and common compiler keywords: a name is
# a struct member or a whole identifier somewhere in the C.
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if inline int long "
    "register restrict return short signed sizeof static struct switch typedef union unsigned void volatile while "
    "alignas alignof bool constexpr false nullptr static_assert thread_local true typeof typeof_unqual "
    "asm fortran".split()
)
# Standard C headers (C89 to C23) and the POSIX ones a PLC runtime commonly includes: a
# variant named like one would put ``math.h`` next to the sources, which ``-I .`` finds
# before the system's.
C_HEADER_STEMS = frozenset(
    "assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal stdalign stdarg "
    "stdatomic stdbit stdbool stdckdint stddef stdint stdio stdlib stdnoreturn string tgmath threads time uchar "
    "wchar wctype unistd fcntl pthread sched semaphore strings endian".split()
)
# Subsystem names the generator itself gives out, and the glue's own names that a
# subsystem name would collide with (``<variant>_config.h``, the state struct's members).
# tests/test_names.py checks these against every committed generated folder, so they
# cannot go stale silently.
GLUE_FILE_STEMS = frozenset({"config", "rnea", "folded"})  # <variant>_config.h, bench/<variant>_rnea.c, _folded.c
GLUE_STATE_MEMBERS = frozenset({"initialized", "primed", "buffers", "glue", "arg", "res", "iw", "w"})
RESERVED_SUBSYSTEM_NAMES = frozenset({REFERENCES_SUBSYSTEM}) | GLUE_FILE_STEMS | GLUE_STATE_MEMBERS
ENVIRONMENT_SUFFIX = "_environment"  # kinds/series_elastic.environment_name: the load's environment node


def name_fields(variant: Variant) -> list[tuple[tuple, str, str]]:
    """(field path, name, what it names) for every name a variant gives."""
    entries: list[tuple[tuple, str, str]] = [(("name",), variant.name, "variant"), (("base", "name"),
                                             variant.base.name, "subsystem")]  # fmt: skip
    for i, link in enumerate(variant.links):
        entries.append((("links", i, "name"), link.name, "subsystem"))
        entries.append((("links", i, "joint", "name"), link.joint.name, "joint"))
    entries += [(("actuators", k, "name"), a.name, "subsystem") for k, a in enumerate(variant.actuators)]
    if variant.tool is not None:
        entries.append((("tool", "name"), variant.tool.name, "subsystem"))
    return entries


def check_names(variant: Variant) -> None:
    """Refuse a name that is a C keyword, shadows a header or Python module, or is one the
    generated folder already uses; raise EntryError with the field path (the loader locates it)."""
    for path, name, what in name_fields(variant):
        problem = _problem(name, what)
        if problem:
            raise EntryError(path, f"'{name}' {problem}; choose another name")
    _check_environment_names(variant)


def _problem(name: str, what: str) -> str | None:
    if name in C_KEYWORDS:
        return "is a C keyword (names become C identifiers and struct members)"
    if what == "variant":
        if name in C_HEADER_STEMS:
            return f"would write {name}.h into the folder, shadowing the C library's <{name}.h>"
        if keyword.iskeyword(name):
            return f"is a Python keyword: the wrapper {name}.py could not be imported"
    if what == "subsystem" and name in RESERVED_SUBSYSTEM_NAMES:
        if name == REFERENCES_SUBSYSTEM:
            return "is the name of the generated reference-law subsystem (<variant>_references.c)"
        if name in GLUE_FILE_STEMS:
            return f"is reserved: the folder already has <variant>_{name}.{'h' if name == 'config' else 'c'}"
        return f"is reserved: the controller state struct has its own member '{name}'"
    return None


def _check_environment_names(variant: Variant) -> None:
    """A node an actuator's kind adds to the SOG (a series elastic actuator's load environment,
    ``<load>_environment``) must not take the name of a subsystem of the variant."""
    joints = {link.joint.name: link for link in variant.links}
    taken = {name: path for path, name, what in name_fields(variant) if what == "subsystem"}
    for actuator in variant.actuators:
        link, kind = joints.get(actuator.joint), kind_of(actuator)
        if kind.extra_nodes is None or link is None:
            continue
        for node in kind.extra_nodes(actuator, link):
            if node.name in taken:
                raise EntryError(taken[node.name], f"'{node.name}' is the name of the node that the actuator "
                                 f"'{actuator.name}' adds at its load '{link.name}'; choose another name")  # fmt: skip


__all__ = ["C_HEADER_STEMS", "C_KEYWORDS", "RESERVED_SUBSYSTEM_NAMES", "check_names", "name_fields"]
