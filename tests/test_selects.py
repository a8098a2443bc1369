"""CasADi's if_else written as one C select (codegen/selects.py): same values, NaN and
infinities included, and the projection clamp down to two compare-selects per element."""

from __future__ import annotations

import math
import re
import subprocess

import casadi as ca
import numpy as np
import pytest

from vdc_compose.codegen.kernels import generate_subsystem_source
from vdc_compose.codegen.selects import fuse_selects
from vdc_compose.kinds import adaptation
from vdc_compose.runtime.build import STRICT_FLAGS, compiler

CONFIG = "#define VDC_REAL double\n#include <math.h>\n" + "".join(
    f"#define VDC_{n.upper()} {n}\n" for n in ("sqrt", "sin", "cos", "fabs", "fmax", "fmin", "tanh")
)


def _kernel(expression, name: str = "k") -> ca.Function:
    x, lo, hi = ca.SX.sym("x", 3), ca.SX.sym("lo", 3), ca.SX.sym("hi", 3)
    return ca.Function(name, [x, lo, hi], [expression(x, lo, hi)], ["x", "lo", "hi"], ["y"])


def _compiled(function: ca.Function, tmp_path) -> ca.Function:
    source, header = generate_subsystem_source("sel", [function], "sel_config.h")
    (tmp_path / "sel_config.h").write_text(CONFIG)
    (tmp_path / "sel.c").write_text(source)
    library = tmp_path / "sel.so"
    subprocess.run([compiler(), "-O2", *STRICT_FLAGS, "-fPIC", "-shared", "-Dcasadi_int=long long",
                    "-I", str(tmp_path), str(tmp_path / "sel.c"), "-o", str(library), "-lm"],
                   check=True, capture_output=True)  # fmt: skip
    return ca.external(function.name(), str(library))


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


EXPRESSIONS = {
    "clamp": adaptation.clamp,
    "select": lambda x, lo, hi: ca.if_else(x > lo, x * hi, lo - x),
    "nested": lambda x, lo, hi: ca.if_else(x < 0, ca.if_else(lo < hi, lo, hi), ca.sqrt(ca.fabs(x)) + hi),
    "shared": lambda x, lo, hi: ca.if_else(x < lo, lo, x) * ca.if_else(x < lo, hi, x),
}


@pytest.mark.parametrize("name", sorted(EXPRESSIONS))
def test_selects_give_the_casadi_values_nan_and_infinity_included(name, tmp_path):
    function = _kernel(EXPRESSIONS[name], name)
    compiled = _compiled(function, tmp_path)
    rng = np.random.default_rng(7)
    specials = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, -1.0]
    for _ in range(60):
        args = [rng.choice(specials, 3) if rng.random() < 0.3 else rng.normal(0, 2, 3) for _ in range(3)]
        args[2] = np.where(rng.random(3) < 0.8, np.abs(args[2]) + 2, args[2])  # mostly lo < hi
        expected = np.array(function(*args)).ravel()
        got = np.array(compiled(*args)).ravel()
        assert all(_same(e, g) for e, g in zip(expected, got)), (name, args, expected, got)


def test_the_clamp_is_two_selects_per_element():
    source, _ = generate_subsystem_source("sel", [_kernel(adaptation.clamp)], "sel_config.h")
    body = source[source.index("static int casadi_f0") :]
    body = body[: body.index("\n}\n")]
    assert len(re.findall(r"\?", body)) == 2 * 3  # two selects for each of the 3 elements
    assert ":0)" not in body and "(!" not in body


def test_a_body_of_another_shape_is_left_alone():
    text = ("static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, "
            "int mem) {\n  casadi_real a0, a1, a2, a3;\n  a0=arg[0][0];\n  a1=(a0<a0);\n  a2=(a1?a0:0);\n"
            "  a1=(!a1);\n  a3=(a1?a0:0);\n  casadi_copy(a0, 1, w);\n  a2=(a2+a3);\n  res[0][0]=a2;\n"
            "  return 0;\n}\n")  # fmt: skip
    assert fuse_selects(text) == text
    fused = fuse_selects(text.replace("  casadi_copy(a0, 1, w);\n", ""))
    assert "  casadi_real a0;\n  a0=arg[0][0];\n  a0=(a0<a0?a0:a0);\n  res[0][0]=a0;\n  return 0;\n" in fused
