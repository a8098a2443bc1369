"""Every clamp in the emitted kernels passes a NaN through (issue 11, item 2).

``fmin(fmax(x, lo), hi)`` turns a NaN into ``lo`` (C's fmax/fmin return the other
argument), so a NaN gain became a full valve command with status 0. Kernels must clamp
with ``adaptation.clamp`` (a NaN stays NaN, the output guard commands the safe state).
CasADi writes the old pattern as two assignments, ``aK=casadi_fmax(..); aK=casadi_fmin(aK,..)``,
so the check follows the temporaries instead of matching text.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import casadi as ca
import pytest

from vdc_compose.codegen.kernels import generate_subsystem_source
from vdc_compose.kinds import adaptation

REPO = Path(__file__).resolve().parents[1]
GENERATED = REPO / "generated"
_ASSIGN = re.compile(r"^\s*(\w+)\s*=\s*(.*);\s*$")
_CALL = re.compile(r"\b(?:casadi_|VDC_)?(fmin|fmax|FMIN|FMAX)\s*\(\s*(\w+)\s*,\s*(\w+)\s*\)")
_NESTED = re.compile(r"\b(?:casadi_|VDC_)?(?:fmin|FMIN)\s*\(\s*(?:casadi_|VDC_)?(?:fmax|FMAX)\s*\(|"
                     r"\b(?:casadi_|VDC_)?(?:fmax|FMAX)\s*\(\s*(?:casadi_|VDC_)?(?:fmin|FMIN)\s*\(")  # fmt: skip


def nan_swallowing_clamps(source: str) -> list[str]:
    """Lines of C that take fmin of an fmax (or fmax of an fmin) of the same value: the
    clamp that turns NaN into a bound. Follows CasADi's temporaries within each function."""
    found = []
    made_by: dict[str, str] = {}  # temporary -> "fmin"/"fmax" of its latest assignment
    for line in source.splitlines():
        if line.startswith(("static", "int ", "}")):
            made_by.clear()  # a new function: new temporaries
        if _NESTED.search(line):
            found.append(line.strip())
            continue
        assign = _ASSIGN.match(line)
        if not assign:
            continue
        target, expression = assign.groups()
        call = _CALL.fullmatch(expression.strip())
        if call:
            kind = call.group(1).lower()
            other = "fmax" if kind == "fmin" else "fmin"
            if other in (made_by.get(call.group(2)), made_by.get(call.group(3))):
                found.append(line.strip())
            made_by[target] = kind
        else:
            made_by.pop(target, None)
    return found


def _kernel_files() -> list[Path]:
    return sorted(p for p in GENERATED.glob("*/**/*.c"))


def test_every_shipped_folder_is_scanned():
    folders = {p.relative_to(GENERATED).parts[0] for p in _kernel_files()}
    assert {"hsea_1dof_linear", "hsea_1dof", "hiab033_arm", "chain_24"} <= folders


@pytest.mark.parametrize("folder", sorted(p.parent.name for p in GENERATED.glob("*/manifest.json")))
def test_no_emitted_kernel_swallows_a_nan_in_a_clamp(folder):
    offenders = {
        str(path.relative_to(GENERATED)): nan_swallowing_clamps(path.read_text())
        for path in sorted((GENERATED / folder).glob("**/*.c"))
    }
    offenders = {k: v for k, v in offenders.items() if v}
    assert not offenders, f"fmin(fmax(..)) clamps (NaN -> bound) in: {offenders}"


def _emitted(expression_of) -> str:
    x, lo, hi = ca.SX.sym("x"), ca.SX.sym("lo"), ca.SX.sym("hi")
    function = ca.Function("probe_clamp", [x, lo, hi], [expression_of(x, lo, hi)])
    source, _ = generate_subsystem_source("probe", [function], "probe_config.h")
    return source


def test_the_scan_finds_the_old_clamp_as_casadi_writes_it():
    assert nan_swallowing_clamps(_emitted(lambda x, lo, hi: ca.fmin(ca.fmax(x, lo), hi)))
    assert nan_swallowing_clamps(_emitted(lambda x, lo, hi: ca.fmax(ca.fmin(x, hi), lo)))
    assert nan_swallowing_clamps("  r = fmin(fmax(x, -1.0), 1.0);\n")
    assert not nan_swallowing_clamps(_emitted(adaptation.clamp))
    assert not nan_swallowing_clamps(_emitted(lambda x, lo, hi: ca.fmax(x, lo) + ca.fmin(x, hi)))


def _linear_controller():
    from vdc_compose import Controller

    controller = Controller(GENERATED / "hsea_1dof_linear")
    assert controller.reset() == 0
    sensors = {name: 0.0 for name in controller.sensor_names}
    sensors.update({"q.load": 0.1, "p_a.hsea": 8e6, "p_b.hsea": 9e6, "p_s": 21e6, "p_t": 0.0})
    references = {name: 0.0 for name in controller.reference_names}
    references["q_d.load"] = 0.1
    return controller, sensors, references


@pytest.mark.parametrize("index", range(5))
def test_linear_hsea_law_with_a_nan_gain_commands_the_safe_state(index):
    """gains[k] = NaN set live: valve 0 and the output-non-finite bit (was u = -1, status 0)."""
    controller, sensors, references = _linear_controller()
    before = controller.step(sensors, references)
    assert before["status"] & controller.status_bits["output_nonfinite"] == 0
    gains = list(controller.get_param("hsea.gains"))
    gains[index] = math.nan
    controller.set_param("hsea.gains", gains)
    after = controller.step(sensors, references)
    assert after["status"] & controller.status_bits["output_nonfinite"], after
    assert after["u.hsea"] == 0.0, after


def test_linear_hsea_law_still_saturates_a_large_finite_command():
    controller, sensors, references = _linear_controller()
    controller.set_param("hsea.gains", [g * 1e6 for g in controller.get_param("hsea.gains")])
    references["q_d.load"] = 0.3
    out = controller.step(sensors, references)
    assert abs(out["u.hsea"]) == 1.0 and out["status"] & controller.status_bits["saturated"], out
