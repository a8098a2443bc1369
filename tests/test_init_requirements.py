"""init() refuses exactly the parameter sets that break a requirement manifest.json states
(the certificate's sufficient conditions: signs, switches, bound ordering, nominal inside),
with the code of the group that fails (issue 11, item 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

VARIANTS = ("hiab033_arm", "hsea_1dof")
PER_ELEMENT = {"finite": lambda v: True, "> 0": lambda v: v > 0, ">= 0": lambda v: v >= 0,
               "0 or 1": lambda v: v in (0.0, 1.0), "-1 or 1": lambda v: v in (-1.0, 1.0),
               "in [0, 1)": lambda v: 0 <= v < 1}  # fmt: skip


@pytest.fixture(scope="module")
def controllers(composed_variants):
    from vdc_compose import Controller

    return {name: Controller(composed_variants[name]) for name in VARIANTS}


def is_rotation(values) -> bool:
    """Independent of the code under test: orthonormal with det +1 within 1e-6."""
    r = np.asarray(values, dtype=float).reshape(3, 3, order="F")
    return bool(np.allclose(r.T @ r, np.eye(3), rtol=0, atol=1e-6) and abs(np.linalg.det(r) - 1) <= 1e-6)


def codes(manifest) -> dict[str, int]:
    return {entry["requirement"]: entry["code"] for entry in manifest["init_codes"] if "requirement" in entry}


def expected_code(manifest, values: dict[str, np.ndarray]) -> int:
    """init's code as manifest.json describes it: the smallest code of the broken groups."""
    code_of, broken = codes(manifest), set()
    for p in manifest["parameters"]:
        v = values[p["name"]]
        if not np.all(np.isfinite(v)):
            broken.add(code_of["finite"])
            continue
        signs = [r for r in p["requires"] if r in PER_ELEMENT and r != "finite"] or ["finite"]
        per_element = p.get("element_requires") or signs * p["size"]
        for requirement, x in zip(per_element, v):
            if not PER_ELEMENT[requirement](x):
                broken.add(code_of[requirement])
        for requirement in p["requires"]:
            if requirement == "rotation matrix" and not is_rotation(v):
                broken.add(code_of[requirement])
            subsystem = p["subsystem"]
            if requirement.startswith("in [") and requirement not in PER_ELEMENT:
                lower, upper = (values[f"{subsystem}.{n}"] for n in requirement[4:-1].split(", "))
                if np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)):
                    if not np.all(lower < upper):
                        broken.add(code_of["lower < upper"])
                    elif not np.all((lower <= v) & (v <= upper)):
                        broken.add(code_of["in [lower, upper]"])
    return min(broken, default=0)


def elements(manifest):
    for p in manifest["parameters"]:
        for k in range(p["size"]):
            yield p, k


def init_with(controller, name: str, k: int, value: float) -> int:
    controller.params = controller.default_params()
    current = controller.get_param(name)
    if isinstance(current, np.ndarray):
        current[k] = value
        controller.set_param(name, current)
    else:
        controller.set_param(name, value)
    return controller.reset()


def parameter_values(controller) -> dict[str, np.ndarray]:
    return {p["name"]: np.atleast_1d(controller.get_param(p["name"])).astype(float)
            for p in controller.manifest["parameters"]}  # fmt: skip


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("value", [-1.0, math.nan, 0.0, 2.0])
def test_init_refuses_exactly_what_the_manifest_requires(controllers, variant, value):
    controller = controllers[variant]
    manifest = controller.manifest
    assert controller.reset() == 0  # the defaults meet every requirement
    wrong = []
    for p, k in elements(manifest):
        got = init_with(controller, p["name"], k, value)
        expected = expected_code(manifest, parameter_values(controller))
        if got != expected:
            wrong.append(f"{p['name']}[{k}] = {value}: init {got}, manifest says {expected}")
    controller.params = controller.default_params()
    controller.reset()
    assert not wrong, "\n".join(wrong[:20])


@pytest.mark.parametrize("variant", VARIANTS)
def test_swapped_bounds_are_refused_as_inverted(controllers, variant):
    controller = controllers[variant]
    inverted = codes(controller.manifest)["lower < upper"]
    pairs = [(p["name"], p["name"][: -len("_lower")] + "_upper") for p in controller.manifest["parameters"]
             if p["name"].endswith("_lower")]  # fmt: skip
    assert pairs
    for lower, upper in pairs:
        controller.params = controller.default_params()
        low, high = controller.get_param(lower), controller.get_param(upper)
        controller.set_param(lower, high)
        controller.set_param(upper, low)
        assert controller.reset() == inverted, (lower, upper)
    controller.params = controller.default_params()
    assert controller.reset() == 0


def test_few_flagship_elements_accept_minus_one(controllers):
    """Issue 11: 333 of 372 elements of the flagship accepted -1. Now 77 of 411 do (the valve
    coefficients' group added 39, none accepting -1: its bounds must be positive), each allowed
    by the certificate: gravity and frame origins (9 + 3), cylinder mount angles and
    Jacobian signs (2 + 2), projection lower bounds that stay below their nominal
    (39 + 12 + 9), and one rotation entry that already is -1."""
    controller = controllers["hiab033_arm"]
    manifest = controller.manifest
    accepted = [(p["name"], k) for p, k in elements(manifest) if init_with(controller, p["name"], k, -1.0) == 0]
    controller.params = controller.default_params()
    controller.reset()
    assert sum(p["size"] for p in manifest["parameters"]) == 411
    by_field: dict[str, int] = {}
    for name, _ in accepted:
        field = name.split(".", 1)[1]
        by_field[field] = by_field.get(field, 0) + 1
    assert by_field == {
        "gravity": 3,
        "origin_translation": 9,
        "theta_lower": 39,
        "friction_lower": 12,
        "cylinder_lower": 9,
        "mount_phi0": 2,
        "jacobian_sign": 2,
        "origin_rotation": 1,
    }, by_field
    assert len(accepted) == 77
    defaults = {p["name"]: p["default"] for p in manifest["parameters"]}
    assert [defaults[n][k] for n, k in accepted if n.endswith("origin_rotation")] == [-1.0]


def test_negative_lambda_is_refused_and_the_step_stays_safe(controllers):
    """lambda_lift = -3 passed init and the lift ran away (issue 11)."""
    controller = controllers["hiab033_arm"]
    not_positive = codes(controller.manifest)["> 0"]
    controller.params = controller.default_params()
    controller.set_param("references.lambda_lift", -3.0)
    assert controller.reset() == not_positive
    sensors = {n: 8.0e6 for n in controller.sensor_names}
    sensors.update({"p_s": 20.0e6, "p_t": 0.0, "q.slew": 0.1, "q.lift": 0.3, "q.tilt": -1.0,
                    "dq.slew": 0.0, "dq.lift": 0.0, "dq.tilt": 0.0})  # fmt: skip
    references = {n: 0.0 for n in controller.reference_names}
    references.update({"q_d.slew": 0.1, "q_d.lift": 0.35, "q_d.tilt": -1.0})
    for _ in range(5):
        out = controller.step(sensors, references)
        assert out["status"] & controller.status_bits["not_initialized"]
        assert all(out[n] == 0.0 for n in controller.output_names if n.startswith("u."))
    controller.params = controller.default_params()
    assert controller.reset() == 0


def test_every_requirement_is_a_condition_of_the_certificate(arm_derivation):
    """One source of truth: each parameter requirement is a condition the prover checks."""
    from vdc_compose.prove import prove

    certificate = prove(arm_derivation)
    checked = {c.name.split(": ", 1)[0] + "." + c.detail.split(" = ", 1)[0] for b in certificate.ledgers
               for c in b.conditions if " = " in c.detail}  # fmt: skip
    for model in arm_derivation.subsystems:
        for p in model.params:
            if any(r != "finite" for r in p.element_requirements):
                assert f"{model.name}.{p.name}" in checked, f"{model.name}.{p.name}"
    assert any("lift_cylinder: friction projection bounds" == c.name for b in certificate.ledgers for c in b.conditions)
