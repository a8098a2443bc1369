"""``compose --fuse``: the step's kernels as one CasADi function (codegen/fused_step.py).

The fused step against the CasADi plan (the same check as the modular step's,
test_step_matches_plan.py), against the modular step tick by tick (adaptation off, every
group on, groups mixed), on bad inputs (the same safe output and status bits), and on a
variant written here with names no shipped file uses.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import FLAGSHIP, REPO, VARIANTS
from test_step_matches_plan import execute_plan, random_inputs

from vdc_compose.pipeline import compose, derive_variant

TOLERANCE = 1e-12


@pytest.fixture(scope="module")
def fused_arm(tmp_path_factory):
    return compose(FLAGSHIP, tmp_path_factory.mktemp("fused"), fuse=True).target


def _switches(derivation) -> dict:
    return {(m.name, p.name): 1.0 for m in derivation.subsystems for p in m.params
            if p.name.endswith("_adapt") and p.size == 1}  # fmt: skip


def _close(got: float, expected: float, tolerance: float = TOLERANCE) -> bool:
    return abs(got - expected) <= tolerance * max(1.0, abs(expected))


def test_fused_folder_is_its_own_and_says_so(fused_arm):
    assert fused_arm.name == "hiab033_arm-fused"
    manifest = json.loads((fused_arm / "manifest.json").read_text())
    assert manifest["emission"] == "fused"
    assert manifest["sources"] == ["hiab033_arm.c", "hiab033_arm_fused.c"]
    functions = {f["name"]: f for f in manifest["fused_step"]["functions"]}
    assert set(functions) == {"hiab033_arm_fused_plain", "hiab033_arm_fused_adapting"}
    # the plain function composes no adaptation law; the adapting one every kernel
    assert not any("adapt" in k for k in functions["hiab033_arm_fused_plain"]["composes"])
    assert "hiab033_arm_column_adapt" in functions["hiab033_arm_fused_adapting"]["composes"]
    modular = json.loads((REPO / "generated" / "hiab033_arm" / "manifest.json").read_text())
    assert "emission" not in modular  # the default stays modular
    assert manifest["input_hash"] != modular["input_hash"]
    assert manifest["inputs"] == modular["inputs"] and manifest["outputs"] == modular["outputs"]
    assert manifest["status_bits"] == modular["status_bits"] and manifest["parameters"] == modular["parameters"]
    assert not (fused_arm / "hiab033_arm_column.c").exists()  # no per-subsystem kernel files


def test_fused_public_header_declares_what_the_modular_one_does(fused_arm):
    import re

    declared = re.compile(r"^\S[^;(]*\b(hiab033_arm_\w+)\(", re.M)
    fused = set(declared.findall((fused_arm / "hiab033_arm.h").read_text()))
    modular = set(declared.findall((REPO / "generated" / "hiab033_arm" / "hiab033_arm.h").read_text()))
    assert fused == modular and "hiab033_arm_step" in fused


def test_fused_step_equals_the_casadi_plan(fused_arm):
    from vdc_compose import Controller

    derivation = derive_variant(FLAGSHIP)
    rng = np.random.default_rng(161)
    checked = 0
    for adapting in (False, True):
        switches = _switches(derivation) if adapting else {}
        for _ in range(10):
            controller = Controller(fused_arm)
            for (owner, name), value in switches.items():
                controller.set_param(f"{owner}.{name}", value)
            assert controller.reset() == 0
            sensors, references = random_inputs(controller, derivation.sog.variant, rng)
            buffers = execute_plan(derivation, sensors, references, switches)
            out = controller.step(sensors, references)
            for model in derivation.subsystems:
                for copy in model.outputs:
                    expected = buffers[(copy.ref.owner, copy.ref.field)][copy.index]
                    assert _close(out[copy.signal.name], expected), (adapting, copy.signal.name)
                    checked += 1
    assert checked > 500


def _pair(modular_folder, fused_folder, settings: dict):
    from vdc_compose import Controller

    pair = [Controller(modular_folder), Controller(fused_folder)]
    for controller in pair:
        for name, value in settings.items():
            controller.set_param(name, value)
        assert controller.reset() == 0
    return pair


def _run_side_by_side(modular_folder, fused_folder, derivation, settings: dict, ticks: int, seed: int) -> int:
    """Both controllers over ``ticks`` ticks of random inputs; returns the values compared."""
    modular, fused = _pair(modular_folder, fused_folder, settings)
    rng = np.random.default_rng(seed)
    compared = 0
    for tick in range(ticks):
        sensors, references = random_inputs(modular, derivation.sog.variant, rng)
        a, b = modular.step(sensors, references), fused.step(sensors, references)
        assert a["status"] == b["status"], tick
        for name, value in a.items():
            # the state (filters, estimates) carries tiny rounding differences forward
            assert _close(b[name], value, TOLERANCE if tick == 0 else 1e-9), (tick, name, value, b[name])
            compared += 1
    return compared


@pytest.mark.parametrize("mode", ["off", "every_group", "mixed"])
def test_fused_step_equals_modular_step_tick_by_tick(fused_arm, mode):
    derivation = derive_variant(FLAGSHIP)
    switches = sorted(_switches(derivation))
    if mode == "off":
        settings = {}
    elif mode == "every_group":
        settings = {f"{o}.{n}": 1.0 for o, n in switches}
    else:  # every other group adapting: the adapting function with some nominal values in use
        settings = {f"{o}.{n}": 1.0 for o, n in switches[::2]}
    compared = _run_side_by_side(REPO / "generated" / "hiab033_arm", fused_arm, derivation, settings, 25, 7)
    assert compared > 25 * 50


def test_bad_inputs_give_the_modular_safe_output_and_flags(fused_arm):
    derivation = derive_variant(FLAGSHIP)
    modular, fused = _pair(REPO / "generated" / "hiab033_arm", fused_arm, {})
    sensors, references = random_inputs(modular, derivation.sog.variant, np.random.default_rng(3))
    cases = [
        {"q.lift": math.nan},
        {"dq.tilt": math.inf},
        {"p_a.lift_cylinder": 45e6},  # outside the sensor's range, and past supply: clamped
        {"p_b.tilt_cylinder": -1e6},
        {"q.tilt": -0.2},  # past the joint limit: sensor_range, the cylinder at its end stop
    ]
    statuses = set()
    for case in cases:
        a = modular.step({**sensors, **case}, references)
        b = fused.step({**sensors, **case}, references)
        assert a["status"] == b["status"], case
        statuses.add(a["status"])
        for name, value in a.items():
            assert _close(b[name], value, 1e-9), (case, name)
    nan_reference = {**references, next(iter(references)): math.nan}
    a, b = modular.step(sensors, nan_reference), fused.step(sensors, nan_reference)
    assert a == b and a["status"] != 0 and all(v == 0 for k, v in b.items() if k != "status")
    # a parameter made NaN between steps (no init): output_nonfinite and the safe state in both
    for controller in (modular, fused):
        controller.set_param("lift_cylinder.force_gain", math.nan)
    a, b = modular.step(sensors, references), fused.step(sensors, references)
    assert a == b and a["status"] != 0 and all(v == 0 for k, v in b.items() if k != "status")
    assert len(statuses | {a["status"]}) >= 3  # the cases exercise different bits


# A two-link crane with names no shipped file uses: mast on a yaw joint, jib on a luff joint.
MODULES = VARIANTS / "modules"
YAW_LUFF = f"""
name: quay_luffer_f16
description: a test crane composed with --fuse, yaw drive and luff ram
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
hydraulics: {{supply_pressure: 21.0e6, tank_pressure: 0.0}}
control: {{rate_hz: 1000.0, force_derivative_filter_hz: 8.0}}
links:
  - include: {MODULES}/links/hiab033_column.yaml
    name: mast
    joint: {{name: yaw}}
  - include: {MODULES}/links/hiab033_lift_boom.yaml
    name: jib
    parent: mast
    joint: {{name: luff}}
actuators:
  - include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml
    name: yaw_drive
    joint: yaw
  - include: {MODULES}/actuators/hiab033_lift_cylinder.yaml
    name: luff_ram
    joint: luff
"""


def test_a_variant_written_here_composes_fused_and_matches_its_plan_and_modular_step(tmp_path):
    from vdc_compose import Controller

    variant = tmp_path / "quay_luffer_f16.yaml"
    variant.write_text(YAW_LUFF)
    ran = subprocess.run([sys.executable, "-m", "vdc_compose", "compose", str(variant), "-o", str(tmp_path / "out"),
                          "--fuse"], capture_output=True, text=True)  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    fused = tmp_path / "out" / "quay_luffer_f16-fused"
    assert json.loads((fused / "manifest.json").read_text())["emission"] == "fused"
    modular = compose(variant, tmp_path / "out").target
    assert modular.name == "quay_luffer_f16" and not (modular / "quay_luffer_f16_fused.c").exists()
    derivation = derive_variant(variant)
    rng = np.random.default_rng(5)
    for _ in range(5):
        controller = Controller(fused)
        sensors, references = random_inputs(controller, derivation.sog.variant, rng)
        buffers = execute_plan(derivation, sensors, references)
        out = controller.step(sensors, references)
        for model in derivation.subsystems:
            for copy in model.outputs:
                assert _close(out[copy.signal.name], buffers[(copy.ref.owner, copy.ref.field)][copy.index])
    settings = {f"{o}.{n}": 1.0 for o, n in _switches(derivation)}
    assert _run_side_by_side(modular, fused, derivation, settings, 10, 11) > 100


@pytest.mark.slow
@pytest.mark.parametrize("variant_path", sorted(VARIANTS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_variant_composes_fused_and_matches_its_plan(variant_path, tmp_path):
    from vdc_compose import Controller

    fused = compose(variant_path, tmp_path, fuse=True).target
    derivation = derive_variant(variant_path)
    rng = np.random.default_rng(17)
    for _ in range(5):
        controller = Controller(fused)
        sensors, references = random_inputs(controller, derivation.sog.variant, rng)
        buffers = execute_plan(derivation, sensors, references)
        out = controller.step(sensors, references)
        for model in derivation.subsystems:
            for copy in model.outputs:
                assert _close(out[copy.signal.name], buffers[(copy.ref.owner, copy.ref.field)][copy.index])


def _step_body(c_file) -> str:
    text = c_file.read_text()
    start = text.index("uint32_t hiab033_arm_step(")
    return text[start:text.index("\n}\n", start)]


def test_each_switch_is_read_once_per_tick_in_both_emissions(fused_arm):
    """The step compares each adaptation switch with 1/2 once, in its switch block; every
    later use (kernel conditions, pointer choices, end checks, commits, outputs) reads
    ``glue.adapting`` (codegen/layout.read_switches_once)."""
    derivation = derive_variant(FLAGSHIP)
    for folder in (REPO / "generated" / "hiab033_arm", fused_arm):
        step = _step_body(folder / "hiab033_arm.c")
        outputs = (folder / "hiab033_arm.c").read_text().split("static VDC_REAL write_outputs(")[1].split("\n}\n")[0]
        for owner, name in _switches(derivation):
            assert step.count(f"p->{owner}.{name} > HIAB033_ARM_HALF") == 1, (folder.name, owner, name)
            assert f"p->{owner}.{name} >" not in outputs
        assert "s->glue.adapting[" in outputs


def test_switches_flipped_live_step_alike_in_both_emissions(fused_arm):
    """Groups switched on and off while running (a different one every third tick): the
    modular and the fused step agree on every output and status word, tick by tick."""
    from vdc_compose import Controller

    derivation = derive_variant(FLAGSHIP)
    switches = sorted(_switches(derivation))
    pair = [Controller(REPO / "generated" / "hiab033_arm"), Controller(fused_arm)]
    for controller in pair:
        assert controller.reset() == 0
    rng = np.random.default_rng(12)
    on = set()
    for tick in range(40):
        if tick % 3 == 0:
            group = switches[(tick // 3) % len(switches)]
            on ^= {group}
            for controller in pair:
                controller.set_param(f"{group[0]}.{group[1]}", 1.0 if group in on else 0.0)
        sensors, references = random_inputs(pair[0], derivation.sog.variant, rng)
        a, b = (c.step(sensors, references) for c in pair)
        assert a["status"] == b["status"], tick
        for name, value in a.items():
            assert _close(b[name], value, TOLERANCE if tick == 0 else 1e-9), (tick, name, value, b[name])
