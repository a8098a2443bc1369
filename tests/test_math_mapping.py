"""A runtime without math.h: every math call of the generated code maps through VDC_*.

The sources are compiled with ``-DVDC_NO_MATH_H`` and a header that maps each macro to
functions of a stand-in "PLC math library"; the objects must then import none of libm's
names, and the controller must give the same outputs as the libm build.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from vdc_compose.codegen.kernels import MATH_FUNCTIONS

LIBM = set(MATH_FUNCTIONS) | {f + "f" for f in MATH_FUNCTIONS} | {"sincos", "sincosf", "isfinite"}


def plc_math_header() -> str:
    lines = ["#define VDC_NO_MATH_H"]
    for name in MATH_FUNCTIONS:
        lines.append(f"#define VDC_{name.upper()}(...) plc_{name}(__VA_ARGS__)")
        two = name in ("fmax", "fmin", "pow", "atan2")
        params = "double x, double y" if two else "double x"
        lines.append(f"double plc_{name}({params});")
    lines.append("int plc_isfinite(double x);")
    lines.append("#define VDC_ISFINITE(x) plc_isfinite(x)")
    return "\n".join(lines) + "\n"


def plc_math_library() -> str:
    body = ["#include <math.h>"]
    for name in MATH_FUNCTIONS:
        two = name in ("fmax", "fmin", "pow", "atan2")
        if two:
            body.append(f"double plc_{name}(double x, double y) {{ return {name}(x, y); }}")
        else:
            body.append(f"double plc_{name}(double x) {{ return {name}(x); }}")
    body.append("int plc_isfinite(double x) { return isfinite(x); }")
    return "\n".join(body) + "\n"


def test_generated_code_needs_no_math_h(arm_generated, tmp_path):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    manifest = json.loads((arm_generated / "manifest.json").read_text())
    (tmp_path / "plc_math.h").write_text(plc_math_header())
    imported = set()
    for source in manifest["sources"]:
        obj = tmp_path / (source + ".o")
        subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-include",
                        str(tmp_path / "plc_math.h"), "-I", str(arm_generated), "-c", str(arm_generated / source),
                        "-o", str(obj)], check=True, capture_output=True)  # fmt: skip
        nm = subprocess.run(["nm", "-u", str(obj)], check=True, capture_output=True, text=True).stdout
        imported |= {line.split()[-1] for line in nm.splitlines() if line.strip()}
    assert not (imported & LIBM), f"libm still called directly: {sorted(imported & LIBM)}"
    assert {"plc_sqrt", "plc_cos", "plc_tanh", "plc_isfinite"} <= imported


def test_mapped_build_gives_the_same_outputs(arm_generated, arm_controller, tmp_path):
    """Built against the stand-in library, the controller computes exactly what the libm build does."""
    import ctypes

    from vdc_compose.runtime.build import build_shared_library

    (tmp_path / "plc_math.h").write_text(plc_math_header())
    (tmp_path / "plc_math.c").write_text(plc_math_library())
    manifest = json.loads((arm_generated / "manifest.json").read_text())
    library = build_shared_library(arm_generated, manifest["sources"], "double",
                                   extra_flags=("-include", str(tmp_path / "plc_math.h")),
                                   extra_sources=(tmp_path / "plc_math.c",))  # fmt: skip
    mapped = ctypes.CDLL(str(library))
    assert hasattr(mapped, "plc_sqrt")
    from vdc_compose import Controller

    twin = Controller(arm_generated)
    twin._lib = mapped  # same layout, other build
    twin._step = mapped.hiab033_arm_step
    twin._step.restype = ctypes.c_uint32
    twin._init = mapped.hiab033_arm_init
    twin.reset()
    arm_controller.reset()
    sensors = {n: 7e6 for n in arm_controller.sensor_names}
    sensors.update({"p_s": 20e6, "p_t": 0.0, "q.slew": 0.2, "q.lift": 0.4, "q.tilt": -1.1, "dq.slew": 0.01,
                    "dq.lift": -0.02, "dq.tilt": 0.03})  # fmt: skip
    references = {n: 0.0 for n in arm_controller.reference_names}
    references.update({"q_d.slew": 0.21, "q_d.lift": 0.39, "q_d.tilt": -1.09})
    for _ in range(5):
        assert twin.step(sensors, references) == arm_controller.step(sensors, references)


SELECTION_CHECK = r"""
#include <math.h>
#include <stdio.h>
#include "{header}"

int main(void) {{
  const double v[] = {{0.0, -0.0, 1.5, -2.25, 1e308, -1e308, INFINITY, -INFINITY, NAN, -NAN}};
  const int n = (int)(sizeof v / sizeof v[0]);
  int i, j, bad = 0;
  for (i = 0; i < n; ++i) {{
    for (j = 0; j < n; ++j) {{
      double x = v[i], y = v[j];
      double a = VDC_FMAX(x, y), b = fmax(x, y), c = VDC_FMIN(x, y), d = fmin(x, y);
      /* equal magnitudes of opposite zero sign may come back either way, as in C */
      if (!((a == b) || (isnan(a) && isnan(b)))) {{ printf("fmax %g %g: %g vs %g\n", x, y, a, b); ++bad; }}
      if (!((c == d) || (isnan(c) && isnan(d)))) {{ printf("fmin %g %g: %g vs %g\n", x, y, c, d); ++bad; }}
    }}
  }}
  return bad;
}}
"""


def test_inline_fmax_fmin_follow_the_c_nan_rule(arm_generated, tmp_path):
    """The default VDC_FMAX/VDC_FMIN are selections, not libm calls: same results as C's
    fmax/fmin on signed zeros, huge values, infinities and NaN (a NaN yields the other)."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    config = arm_generated / "hiab033_arm_config.h"
    assert "#define VDC_FMAX(x, y) ((x) > (y) || (y) != (y) ? (x) : (y))" in config.read_text()
    (tmp_path / "check.c").write_text(SELECTION_CHECK.format(header=config))
    exe = tmp_path / "check"
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Werror", str(tmp_path / "check.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True)  # fmt: skip
    ran = subprocess.run([str(exe)], capture_output=True, text=True)
    assert ran.returncode == 0, ran.stdout


def test_selection_check_refuses_a_nan_swallowing_max(tmp_path):
    """The check above fails for a max that gets NaN wrong (the plain ternary)."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    header = tmp_path / "wrong_config.h"
    header.write_text("#define VDC_FMAX(x, y) ((x) > (y) ? (x) : (y))\n#define VDC_FMIN(x, y) fmin(x, y)\n")
    (tmp_path / "check.c").write_text(SELECTION_CHECK.format(header=header))
    exe = tmp_path / "check"
    subprocess.run([cc, "-std=c99", "-O2", str(tmp_path / "check.c"), "-o", str(exe), "-lm"], check=True,
                   capture_output=True)  # fmt: skip
    assert subprocess.run([str(exe)], capture_output=True, text=True).returncode != 0
