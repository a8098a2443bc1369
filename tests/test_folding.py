"""Kernels folded to their place in the plan (codegen/folding.py) compute what the generic
kernel computes on the constants it is given there, and the glue binds its tables once."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
from conftest import FLAGSHIP

from vdc_compose.codegen.folding import fold_plan
from vdc_compose.kinds.model import Kernel
from vdc_compose.pipeline import derive_variant


def _derivation():
    derived = derive_variant(FLAGSHIP)
    return derived[0] if isinstance(derived, tuple) else derived


def test_root_link_and_leaf_link_kernels_are_folded():
    """The fixed base's zero twists fold into the root link's forward kernel, the leaf's
    empty child sum into its backward kernel; every other kernel stays generic."""
    plan, folded = fold_plan(_derivation())
    assert {f.generic: sorted(f.constants) for f in folded} == {
        "hiab033_arm_column_forward": ["V_parent", "V_r_parent", "dV_r_parent"],
        "hiab033_arm_tilt_boom_backward": ["child_sum"],
    }
    by_name = {f.function.name(): f for f in folded}
    for step in plan:
        if isinstance(step, Kernel) and step.function.name() in by_name:
            generic = _generic(step.function.name()).n_instructions()
            limit = 0.5 * generic if step.role == "forward" else generic  # 475 -> 126; 124 -> 112
            assert step.function.n_instructions() < limit


def _generic(name: str) -> ca.Function:
    return next(k.function for k in _derivation().kernels if k.function.name() + "_folded" == name)


def test_folded_kernels_equal_the_generic_ones_on_their_constants():
    rng = np.random.default_rng(3)
    for f in fold_plan(_derivation())[1]:
        generic = _generic(f.function.name())
        for _ in range(20):
            args = [rng.normal(size=generic.size_in(i)) for i in range(generic.n_in())]
            fixed = [np.reshape(f.constants[generic.name_in(i)], generic.size_in(i), order="F")
                     if generic.name_in(i) in f.constants else a for i, a in enumerate(args)]  # fmt: skip
            for got, want in zip(f.function.call(fixed), generic.call(fixed)):
                np.testing.assert_allclose(np.array(got), np.array(want), rtol=1e-12, atol=1e-12)


def test_manifest_lists_the_folded_file(arm_generated):
    manifest = json.loads((arm_generated / "manifest.json").read_text())
    names = [f["name"] for f in manifest["folded_kernels"]]
    assert names == ["hiab033_arm_column_forward_folded", "hiab033_arm_tilt_boom_backward_folded"]
    assert "hiab033_arm_folded.c" in manifest["sources"]
    glue = (arm_generated / "hiab033_arm.c").read_text()
    assert "hiab033_arm_column_forward_folded(s->arg + " in glue
    # the tables are bound outside the step's path, only when an address moved
    step = glue[glue.index("uint32_t hiab033_arm_step(") :]
    assert "bind_tables(s, p);" in step and "s->res[" not in step
