"""A cylinder kernel reads its joint's sin/cos from the link kernel and its mounting
angle's from a cache refreshed on a parameter change (codegen/trigonometry.py)."""

from __future__ import annotations

import casadi as ca
import numpy as np
from conftest import FLAGSHIP
from test_step_matches_plan import execute_plan, random_inputs

from vdc_compose.codegen.folding import fold_plan
from vdc_compose.codegen.trigonometry import share_trigonometry
from vdc_compose.kinds.model import Kernel
from vdc_compose.pipeline import derive_variant


def _derivation():
    derived = derive_variant(FLAGSHIP)
    return derived[0] if isinstance(derived, tuple) else derived


def _trig_ops(function: ca.Function) -> int:
    return sum(function.instruction_id(k) in (ca.OP_SIN, ca.OP_COS) for k in range(function.n_instructions()))


def test_cylinder_kernels_compute_no_sine_and_equal_the_generic_ones():
    derivation = _derivation()
    plan, shared, caches = share_trigonometry(fold_plan(derivation)[0])
    assert sorted(s.generic for s in shared) == ["hiab033_arm_lift_cylinder_control",
                                                 "hiab033_arm_tilt_cylinder_control"]  # fmt: skip
    assert sorted(f"{c.parameter.owner}.{c.parameter.field}" for c in caches) == [
        "lift_cylinder.mount_phi0", "tilt_cylinder.mount_phi0"]  # fmt: skip
    generic = {k.function.name(): k.function for k in derivation.kernels}
    rng = np.random.default_rng(9)
    for step in plan:
        if not (isinstance(step, Kernel) and step.function.name().endswith("_shared_trig")):
            continue
        f = step.function
        original = generic[f.name().removesuffix("_shared_trig")]
        assert _trig_ops(original) == 2 and _trig_ops(f) == 0
        names = [f.name_in(i) for i in range(f.n_in())]
        for _ in range(20):
            args = [rng.uniform(0.5, 1.5, f.size_in(i)) for i in range(original.n_in())]
            q, phi = (float(np.ravel(args[names.index(n)])[0]) for n in ("q", "mount_phi0"))
            joint = np.array([np.cos(q), np.sin(q), 0, -np.sin(q), np.cos(q), 0, 0, 0, 1])
            cache = np.array([phi, np.sin(phi), np.cos(phi)])
            for got, want in zip(f.call([*args, joint, cache]), original.call(args)):
                np.testing.assert_allclose(np.array(got), np.array(want), rtol=1e-12, atol=1e-12)


def test_a_mounting_angle_changed_at_run_time_takes_effect_on_the_next_step(arm_generated):
    from vdc_compose import Controller

    derivation = _derivation()
    rng = np.random.default_rng(4)
    controller = Controller(arm_generated)
    assert controller.reset() == 0
    sensors, references = random_inputs(controller, derivation.sog.variant, rng)
    phi = controller.get_param("lift_cylinder.mount_phi0") + 0.05
    controller.set_param("lift_cylinder.mount_phi0", phi)  # in place, no init: the cache is stale
    buffers = execute_plan(derivation, sensors, references, {("lift_cylinder", "mount_phi0"): phi})
    out = controller.step(sensors, references)
    for name, ref in (("u.lift_cylinder", ("lift_cylinder", "u")), ("f_pr.lift_cylinder", ("lift_cylinder", "f_pr"))):
        expected = buffers[ref][0]
        assert abs(out[name] - expected) <= 1e-12 * max(1.0, abs(expected)), name
    controller.set_param("lift_cylinder.mount_phi0", float("nan"))
    out = controller.step(sensors, references)
    assert "output_nonfinite" in controller.status_names(int(out["status"]))
