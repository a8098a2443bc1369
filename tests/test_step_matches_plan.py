"""The generated C step against the derivation's plan executed in Python with the
CasADi functions it came from: same outputs to 1e-12 on random states, every variant.

This checks the glue (argument wiring, sums, copies, buffer layout), which the
per-kernel comparison does not see.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SHIPPED

from vdc_compose.derive import Accumulate
from vdc_compose.kinds.model import Copy, Kernel
from vdc_compose.pipeline import derive_variant


def execute_plan(derivation, sensors: dict, references: dict, overrides: dict | None = None) -> dict:
    """Run the plan in Python; returns the buffers (state at its init values). ``overrides``:
    (subsystem, parameter) -> value instead of the default (an adaptation switch set)."""
    params = {(m.name, p.name): np.array(p.default, dtype=float) for m in derivation.subsystems for p in m.params}
    params.update({key: np.atleast_1d(np.array(value, dtype=float)) for key, value in (overrides or {}).items()})
    buffers: dict = {}

    def value(ref):
        if ref.source == "sensor":
            return np.array([sensors[ref.field]])
        if ref.source == "reference":
            return np.array([references[ref.field]])
        if ref.source in ("param", "adaptive"):  # adaptation off: the nominal value
            return params[(ref.owner, ref.field)]
        if ref.source == "buffer":
            return buffers.get((ref.owner, ref.field), np.zeros(ref.size))
        if ref.source == "state":
            return np.zeros(ref.size)  # first step after init: primed = 0, filters at 0
        raise ValueError(ref.source)

    for step in derivation.plan:
        if isinstance(step, Kernel):
            if step.enabled_by is not None and value(step.enabled_by)[0] <= 0.5:
                target, source = step.otherwise
                buffers[(target.owner, target.field)] = value(source).copy()
                continue
            out = step.function(*[value(a) for a in step.args])
            out = out if isinstance(out, tuple) else (out,)
            for ref, result in zip(step.results, out):
                buffers[(ref.owner, ref.field)] = np.array(result, dtype=float).ravel()
        elif isinstance(step, Accumulate):
            buffers[(step.target.owner, step.target.field)] = value(step.target) + value(step.source)
        elif isinstance(step, Copy):
            target = value(step.target).copy()
            target[step.target_index] = value(step.source)[step.source_index]
            buffers[(step.target.owner, step.target.field)] = target
    return buffers


def random_inputs(controller, variant, rng):
    sensors = {"p_s": variant.hydraulics.supply_pressure, "p_t": variant.hydraulics.tank_pressure}
    for link in variant.links:
        lim = link.joint.limits
        sensors[f"q.{link.joint.name}"] = rng.uniform(lim.lower + 0.05, lim.upper - 0.05)
        sensors[f"dq.{link.joint.name}"] = rng.normal(0, 0.1)
    for a in variant.actuators:
        sensors[f"p_a.{a.name}"], sensors[f"p_b.{a.name}"] = rng.uniform(2e6, 18e6, 2)
    for name in controller.sensor_names:  # platform estimates and anything else: small motion
        sensors.setdefault(name, rng.normal(0, 0.05))
    references = {name: rng.normal(0, 0.05) for name in controller.reference_names}
    for name in controller.reference_names:
        joint = name.split(".", 1)[1]
        if name.startswith("q_d.") and f"q.{joint}" in sensors:
            references[name] = sensors[f"q.{joint}"] + rng.normal(0, 0.01)
        if name.startswith("x_d.tcp."):
            references[name] = 0.0  # set below from the plan's own TCP position
    return sensors, references


@pytest.mark.parametrize("variant_path", SHIPPED, ids=lambda p: p.stem)
def test_c_step_equals_python_plan(variant_path, composed_variants):
    from vdc_compose import Controller

    derivation = derive_variant(variant_path)
    folder = composed_variants[variant_path.stem]
    rng = np.random.default_rng(21)
    checked = 0
    for _ in range(30):
        controller = Controller(folder)  # fresh state: first step after init
        sensors, references = random_inputs(controller, derivation.sog.variant, rng)
        buffers = execute_plan(derivation, sensors, references)
        out = controller.step(sensors, references)
        for model in derivation.subsystems:
            for copy in model.outputs:
                expected = buffers[(copy.ref.owner, copy.ref.field)][copy.index]
                got = out[copy.signal.name]
                assert abs(got - expected) <= 1e-12 * max(1.0, abs(expected)), copy.signal.name
                checked += 1
    assert checked > 100
