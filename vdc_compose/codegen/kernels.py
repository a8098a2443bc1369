"""CasADi C code for one subsystem's kernels, made to compile clean and strict.

CasADi's calling convention passes work pointers (``iw``, ``w``) and a memory index
that small kernels do not use; under ``-Wall -Wextra -Werror`` those are errors. We
mark them used with ``(void)`` statements inserted at the top of each function body
instead of silencing the warning, and refuse to emit if the generated text no longer
has the shape this was written for (the CasADi version is pinned in pyproject.toml).
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import casadi as ca

from vdc_compose.codegen.selects import fuse_selects

CODEGEN_OPTIONS = {
    "with_header": True,
    "with_export": False,
    "with_mem": False,
    "include_math": False,
    "casadi_real": "VDC_REAL",
    "casadi_int": "int",
}
# Every math call goes through a VDC_* macro of <prefix>_config.h, so that a PLC runtime
# without math.h (or a float build) can map it.
MATH_FUNCTIONS = ("sqrt", "sin", "cos", "tan", "tanh", "fabs", "fmax", "fmin", "exp", "log", "pow",
                  "atan2", "asin", "acos", "atan", "floor", "ceil", "sinh", "cosh")
_MATH_CALL = re.compile(r"(?<![\w.])(" + "|".join(MATH_FUNCTIONS) + r")\(")
# CasADi guards every argument read and result write against a null pointer, so that a
# caller may skip optional inputs and unwanted outputs. The glue in <prefix>.c always
# passes every argument and result (and so do casadi.external and the bench harness),
# so the guards are dead branches on the 1 kHz path: about a quarter of a kernel's
# instructions. They are removed; a kernel's contract is that every pointer is valid.
_ARG_READ = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_RES_GUARD = re.compile(r"if \(res\[(\d+)\]!=0\) (?=res\[\1\]\[\d+\]=)")
_SIGNATURE = re.compile(r"^((?:static )?(?:int|void|casadi_int|casadi_real|const char\*|const casadi_int\*) "
                        r"\w+\((?P<params>[^)]*)\)) ?\{$", re.M)  # fmt: skip


def generate_subsystem_source(basename: str, functions: list[ca.Function], config_header: str
                              ) -> tuple[str, str]:
    """Return (C source, header) text for ``functions`` as file ``basename``.c/.h."""
    generator = ca.CodeGenerator(f"{basename}.c", CODEGEN_OPTIONS)
    for function in functions:
        generator.add(function)
    with tempfile.TemporaryDirectory() as tmp:
        generator.generate(str(Path(tmp)) + "/")
        source = (Path(tmp) / f"{basename}.c").read_text()
        header = (Path(tmp) / f"{basename}.h").read_text()
    return _strict(source, config_header), _header(header, config_header)


def _used(params: str) -> list[str]:
    names = []
    for part in params.split(","):
        part = part.strip()
        if not part or part == "void":
            continue
        names.append(re.split(r"[\s*]+", part)[-1])
    return names


def _strict(source: str, config_header: str) -> str:
    count = 0

    def mark_used(match: re.Match) -> str:
        nonlocal count
        count += 1
        names = _used(match.group("params"))
        voids = "".join(f"\n  (void){name};" for name in names)
        return match.group(0) + voids

    source, _ = _SIGNATURE.subn(mark_used, source)
    source = _ARG_READ.sub(r"arg[\1][\2]", source)
    source = _RES_GUARD.sub("", source)
    source = fuse_selects(source)  # if_else as one C select (selects.py)
    source = _MATH_CALL.sub(lambda m: f"VDC_{m.group(1).upper()}(", source)
    if count == 0 or "casadi_f0" not in source:
        raise RuntimeError("unexpected CasADi code layout; check the pinned CasADi version")
    marker = "#ifndef casadi_real"
    if marker not in source:
        raise RuntimeError("unexpected CasADi code layout (no casadi_real switch)")
    note = ("/* Every kernel below reads all its arguments and writes all its results: each\n"
            " * arg[i] and res[i] pointer must be valid (CasADi's optional null pointers are\n"
            " * not supported; the step in the controller source passes them all). */\n")
    return source.replace(marker, f'#include "{config_header}"\n\n{note}{marker}', 1)


def _header(header: str, config_header: str) -> str:
    marker = "#ifndef casadi_real"
    return header.replace(marker, f'#include "{config_header}"\n\n{marker}', 1)
