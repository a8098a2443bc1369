"""A forward kernel and the adaptation kernel that reads it, fused for the ticks a group
adapts (codegen/fusion.py): the fused function is the two kernels one after the other, and
the C step with every group adapting equals the plan run with the generic kernels."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import FLAGSHIP, REPO, SHIPPED
from test_step_matches_plan import execute_plan, random_inputs

from vdc_compose.codegen.folding import fold_plan
from vdc_compose.codegen.fusion import Alternative, fuse_adaptation
from vdc_compose.kinds.model import Kernel
from vdc_compose.pipeline import derive_variant


def _derivation(path=FLAGSHIP):
    derived = derive_variant(path)
    return derived[0] if isinstance(derived, tuple) else derived


def test_each_link_forward_kernel_is_fused_with_its_adapt_kernel():
    plan, fused = fuse_adaptation(fold_plan(_derivation())[0])
    kinds = {f.kernels for f in fused}
    for link in ("lift_boom", "tilt_boom"):
        assert (f"hiab033_arm_{link}_forward", f"hiab033_arm_{link}_adapt") in kinds
    assert ("hiab033_arm_column_forward_folded", "hiab033_arm_column_adapt") in kinds
    names = [s.function.name() for s in plan if isinstance(s, Kernel)]
    assert not any(name.endswith("_adapt") for name in names)  # run inside the fused kernels only
    for step in plan:
        if isinstance(step, Alternative):  # the shared regressor: fewer operations than the two
            pair = [k for f in fused if f.function.name() == step.adapting.function.name() for k in f.kernels]
            generic = {k.function.name(): k.function for k in _derivation().kernels}
            separate = step.plain.function.n_instructions() + generic[pair[1]].n_instructions()
            assert step.adapting.function.n_instructions() < separate


def test_fused_kernels_compute_the_two_kernels_in_turn():
    derivation = _derivation()
    plan, fused = fuse_adaptation(fold_plan(derivation)[0])
    generic = {k.function.name(): k for k in derivation.kernels}
    rng = np.random.default_rng(5)
    for step in plan:
        if not isinstance(step, Alternative):
            continue
        adapting, plain = step.adapting, step.plain
        adapt = generic[next(f.kernels[1] for f in fused if f.function is adapting.function)]
        for _ in range(10):
            args = [rng.normal(size=adapting.function.size_in(i)) for i in range(adapting.function.n_in())]
            values = dict(zip(adapting.args, args))
            first = plain.function.call([values[r] for r in plain.args])
            buffers = {**values, **dict(zip(plain.results, first))}
            second = adapt.function.call([buffers[r] for r in adapt.args])
            got = adapting.function.call(args)
            for want, have in zip([*first, *second], got):
                np.testing.assert_allclose(np.array(have), np.array(want), rtol=1e-12, atol=1e-12)


def test_manifest_and_glue_name_the_fused_kernels(arm_generated):
    manifest = json.loads((arm_generated / "manifest.json").read_text())
    fused = {f["name"]: f for f in manifest["fused_kernels"]}
    assert fused["hiab033_arm_lift_boom_forward_adapting"]["fuses"] == [
        "hiab033_arm_lift_boom_forward", "hiab033_arm_lift_boom_adapt"]  # fmt: skip
    glue = (arm_generated / "hiab033_arm.c").read_text()
    step = glue[glue.index("uint32_t hiab033_arm_step(") :]
    # the switch is compared once, in its block; the kernel choice reads the slot it sets
    slot = re.search(r"if \(p->lift_boom\.theta_adapt > HIAB033_ARM_HALF\) \{\n    if \(!(s->glue\.adapting\[\d+\])\)",
                     step).group(1)  # fmt: skip
    switch = slot
    assert f"if ({switch}) {{\n  hiab033_arm_lift_boom_forward_adapting(" in step
    assert f"if (!({switch})) {{\n  hiab033_arm_column_forward(" in step  # lift_boom runs column's code
    assert "hiab033_arm_lift_boom_adapt(" not in step


@pytest.mark.parametrize("variant_path", SHIPPED, ids=lambda p: p.stem)
def test_c_step_with_every_group_adapting_equals_the_plan(variant_path):
    """The committed folder (byte-identical to what compose writes, test_compose) stepped with
    every adaptation group on, against the plan run with the generic kernels."""
    from vdc_compose import Controller

    derivation = _derivation(variant_path)
    switches = {(m.name, p.name): 1.0 for m in derivation.subsystems for p in m.params
                if p.name.endswith("_adapt") and p.size == 1}  # fmt: skip
    folder = REPO / "generated" / variant_path.stem
    rng = np.random.default_rng(22)
    checked = 0
    for _ in range(10):
        controller = Controller(folder)
        for (owner, name), value in switches.items():
            controller.set_param(f"{owner}.{name}", value)
        assert controller.reset() == 0
        sensors, references = random_inputs(controller, derivation.sog.variant, rng)
        buffers = execute_plan(derivation, sensors, references, switches)
        out = controller.step(sensors, references)
        for model in derivation.subsystems:
            for copy in model.outputs:
                expected = buffers[(copy.ref.owner, copy.ref.field)][copy.index]
                got = out[copy.signal.name]
                assert abs(got - expected) <= 1e-12 * max(1.0, abs(expected)), copy.signal.name
                checked += 1
    assert checked > 30
