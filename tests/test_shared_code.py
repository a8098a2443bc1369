"""Kernels with identical C run from one copy (codegen/emit.py: shared_code).

Links and actuators of one kind have the same kernel text, since their parameters are
run-time data. The step calls the first such kernel for all of them, so N links keep
one copy of the code in the instruction cache. That the outputs stay right is checked
by tests/test_step_matches_plan.py, against each subsystem's own CasADi functions; here:
the glue calls what the manifest says, only identical texts are shared, and the parser
refuses a file it does not understand.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from vdc_compose.codegen.emit import kernel_bodies, shared_code

GENERATED = Path(__file__).resolve().parents[1] / "generated"
# a kernel call of the step: its slice of the state's pointer tables (bind_tables)
CALL = re.compile(r"^  (\w+)\(s->arg \+ \d+, s->res \+ \d+, s->iw, s->w, 0\);$", re.M)


def _manifest(name: str) -> dict:
    return json.loads((GENERATED / name / "manifest.json").read_text())


@pytest.mark.parametrize("name", ["hiab033_arm", "chain_06", "hiab033_wrist"])
def test_the_step_calls_what_the_manifest_says(name):
    manifest = _manifest(name)
    glue = (GENERATED / name / f"{manifest['prefix']}.c").read_text()
    called = CALL.findall(glue)
    runs = {k: v for s in manifest["subsystems"] for k, v in s["step_runs_code_of"].items()}
    kernels = [k for s in manifest["subsystems"] for k in s["kernels"]]
    folded = {f["specialises"]: f["name"] for f in manifest["folded_kernels"]}  # codegen/folding.py
    # codegen/fusion.py: a switched kernel fused into the one it reads runs only inside it
    fused = manifest["fused_kernels"]
    kernels = [k for k in kernels if k not in {f["fuses"][1] for f in fused}]
    # codegen/trigonometry.py: a kernel reading its joint's sin/cos runs as its copy
    trig = {f["specialises"]: f["step_runs_code_of"] or f["name"] for f in manifest["shared_trig_kernels"]}
    expected = [folded.get(k) or trig.get(k) or runs.get(k, k) for k in kernels]
    expected += [f["step_runs_code_of"] or f["name"] for f in fused]
    assert sorted(called) == sorted(expected)
    assert not set(runs) & set(called), "a shared kernel is still called by its own name"
    assert all(v not in runs for v in runs.values()), "sharing must point at a kernel that runs its own code"


def test_a_chain_of_equal_links_runs_one_copy():
    manifest = _manifest("chain_06")
    runs = {k: v for s in manifest["subsystems"] for k, v in s["step_runs_code_of"].items()}
    for i in range(2, 7):
        assert runs[f"chain_06_link_{i:02d}_forward"] == "chain_06_link_01_forward"
        assert runs[f"chain_06_cylinder_{i:02d}_control"] == "chain_06_cylinder_01_control"


def test_shared_kernels_have_identical_text():
    """Every pair the manifest shares is byte-identical C once the local name is neutral."""
    manifest = _manifest("hiab033_arm")
    bodies = {}
    for s in manifest["subsystems"]:
        bodies.update(kernel_bodies((GENERATED / "hiab033_arm" / s["kernel_files"][0]).read_text()))
    runs = {k: v for s in manifest["subsystems"] for k, v in s["step_runs_code_of"].items()}
    assert runs, "the flagship's three links should share their kernels"
    for kernel, canonical in runs.items():
        assert bodies[kernel] == bodies[canonical]


def test_different_text_is_never_shared():
    bodies = {"a": "x=1.0;", "b": "x=1.0;", "c": "x=1.0000000000000002;", "d": "x=1.0;"}
    assert shared_code(bodies, ["a", "b", "c", "d"]) == {"b": "a", "d": "a"}
    assert shared_code(bodies, ["c", "a"]) == {}


def test_text_that_reads_file_local_data_is_never_shared():
    """Same text, but a name that may mean something else in another file (a constant
    table, another function): not shared. CasADi's generic helpers are fine."""
    local = {"a": "x=casadi_c0[1];", "b": "x=casadi_c0[1];"}
    assert shared_code(local, ["a", "b"]) == {}
    generic = {"a": "casadi_real x=casadi_fmax(y,casadi_sq(z));", "b": "casadi_real x=casadi_fmax(y,casadi_sq(z));"}
    assert shared_code(generic, ["a", "b"]) == {"b": "a"}


def test_the_parser_refuses_an_unknown_layout():
    with pytest.raises(RuntimeError, match="unexpected CasADi code layout"):
        kernel_bodies("int f(void) { return 0; }\n")
    source = (GENERATED / "hiab033_arm" / "hiab033_arm_column.c").read_text()
    # a wrapper that no longer forwards to its static function: the pairing is lost
    broken = source.replace("  return casadi_f0(arg, res, iw, w, mem);", "  return 0;", 1)
    with pytest.raises(RuntimeError, match="unexpected CasADi code layout"):
        kernel_bodies(broken)
