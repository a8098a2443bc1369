"""Every registered kind passes the same checks, with no test code of its own (issue 12).

Parametrised over ``kinds/registry.py`` (Crocoddyl's ``test_residuals`` habit): a kind is tested
by being registered. Each check runs on the kind's *example variant*: the first shipped variant
that uses the kind, or, for a kind no shipped variant uses, the minimal variant its module
provides (``Kind.example``), built here next to the shipped parts.

- its schema example composes (derive + prove: proven or checked, or said uncertified for a controller kind);
- its generated C kernels agree with their CasADi functions (1e-12);
- a sign flip in its ledger is refuted by the prover;
- its kernels are byte-identical across two variants (the example and a renamed copy with other
  hydraulic figures: parameters are run-time data, the code must not change);
- its plant part agrees with its controller part at rest (piston position and dx/dq).
"""

from __future__ import annotations

import dataclasses
import re
import subprocess
from functools import cache
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from conftest import REPO

from vdc_compose.kinds import registry
from vdc_compose.kinds.protocol import PYTHON_MATH, Kind
from vdc_compose.kinds.registry import KINDS, kind_of, kind_of_node

VARIANTS = REPO / "variants"
SHIPPED = sorted([*VARIANTS.glob("*.yaml"), *(VARIANTS / "linear").glob("*.yaml")])
RELATIVE = 1e-12
ids = [kind.name for kind in KINDS]


@cache
def _derivation(path: Path):
    from vdc_compose.pipeline import derive_variant

    return derive_variant(path)


def kinds_used(derivation) -> set[str]:
    """Names of the kinds a derivation is built from (nodes, reference law, controller)."""
    sog = derivation.sog
    used = {kind_of_node(node).name for node in sog.nodes}
    used.add(kind_of(sog.variant.reference).name)
    if derivation.controller != "vdc":
        used = {registry.controller_kind(derivation.controller).name}
    return used


@cache
def _example_dir() -> Path:
    """A folder beside the shipped parts (symlinks), where the kinds' own examples are written."""
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="vdc-kind-examples-"))
    for entry in VARIANTS.iterdir():
        (folder / entry.name).symlink_to(entry)
    return folder


def example_path(kind: Kind) -> Path:
    """The kind's example variant: a shipped one that uses it, else the one its module gives."""
    for path in SHIPPED:
        if kind.name in kinds_used(_derivation(path)):
            return path
    assert kind.example, f"{kind.name}: no shipped variant uses it, so its module must give an example"
    path = _example_dir() / f"example_{kind.name}.yaml"
    path.write_text(kind.example)
    return path


def models_of(derivation, kind: Kind):
    """The subsystem models a kind contributed to a derivation."""
    sog = derivation.sog
    names = {node.name for node in sog.nodes if kind_of_node(node) is kind}
    return [m for m in derivation.subsystems if m.name in names or m.kind == kind.name]


@pytest.fixture(params=KINDS, ids=ids)
def kind(request) -> Kind:
    return request.param


@pytest.fixture
def derivation(kind):
    derivation = _derivation(example_path(kind))
    assert kind.name in kinds_used(derivation)
    return derivation


def test_example_composes(kind, derivation):
    from vdc_compose.prove import prove

    certificate = prove(derivation)
    if kind.role == "controller":
        assert certificate.uncertified == kind.uncertified != ""
    else:
        assert certificate.status in ("PROVEN", "CHECKED") and not certificate.failures, certificate.failures
    assert models_of(derivation, kind), f"{kind.name} contributed no model"


def test_kernels_match_casadi(kind, derivation, tmp_path):
    from test_kernels_match_casadi import argument_values

    from vdc_compose.codegen.emit import render
    from vdc_compose.runtime.build import STRICT_FLAGS, compiler

    emission = render(derivation)
    for name, text in emission.files.items():
        if name.endswith((".c", ".h")) and "/" not in name:
            (tmp_path / name).write_text(text)
    rng = np.random.default_rng(12)
    checked = 0
    for model in models_of(derivation, kind):
        source = tmp_path / f"{derivation.prefix}_{model.name}.c"
        library = tmp_path / f"{model.name}.so"
        subprocess.run([compiler(), "-O2", *STRICT_FLAGS, "-fPIC", "-shared", "-DVDC_REAL=double",
                        "-Dcasadi_int=long long", "-I", str(tmp_path), str(source), "-o", str(library), "-lm"],
                       check=True, capture_output=True)  # fmt: skip
        defaults = {p.name: list(p.default) for p in model.params}
        for kernel in model.kernels:
            external = ca.external(kernel.function.name(), str(library))
            for _ in range(10):
                args = argument_values(kernel.function, defaults, rng)
                want, got = kernel.function(*args), external(*args)
                want = want if isinstance(want, tuple) else (want,)
                got = got if isinstance(got, tuple) else (got,)
                for w, g in zip(want, got):
                    w, g = np.array(w).ravel(), np.array(g).ravel()
                    assert np.all(np.abs(w - g) <= RELATIVE * np.maximum(1.0, np.abs(w))), kernel.function.name()
            checked += 1
    assert checked > 0


def test_sign_flip_in_its_ledger_is_refuted(kind, derivation, monkeypatch):
    from vdc_compose.prove import prove

    if kind.ledger is None:
        pytest.skip(f"{kind.name} states no ledger: {kind.uncertified}")
    flipped = []

    def flipping_ledger(ctx, node):
        book = kind.ledger(ctx, node)
        if book.terms and not flipped:
            first = book.terms[0]
            book.terms[0] = dataclasses.replace(first, sign=-first.sign)
            flipped.append(first)
        return book

    monkeypatch.setitem(registry.BY_NAME, kind.name, dataclasses.replace(kind, ledger=flipping_ledger))
    certificate = prove(derivation)
    if not flipped:
        # A law outside the SOG (a reference law) has no power terms, only conditions, if any.
        assert kind.role == "reference"
        pytest.skip(f"{kind.name}: a reference law; its ledger has no power terms")
    assert certificate.refuted
    assert any(flipped[0].cut in failure for failure in certificate.failures), certificate.failures


def _kernel_files(derivation, kind) -> dict[str, str]:
    from vdc_compose.codegen.emit import render

    files = render(derivation).files
    prefix = derivation.prefix
    out = {}
    for model in models_of(derivation, kind):
        for suffix in (".c", ".h"):
            text = files[f"{prefix}_{model.name}{suffix}"]
            out[model.name + suffix] = re.sub(rf"\b{prefix}_", "PREFIX_", text).replace(prefix.upper(), "PREFIX")
    return out


def test_kernels_byte_identical_across_two_variants(kind, derivation):
    from vdc_compose.derive import derive
    from vdc_compose.sog import build_sog
    from vdc_compose.variant.schema import Hydraulics

    variant = derivation.sog.variant
    other = variant.model_copy(update={"name": f"{variant.name}_other",
                                       "hydraulics": Hydraulics(supply_pressure=18.0e6, tank_pressure=0.3e6)})
    assert _kernel_files(derivation, kind) == _kernel_files(derive(build_sog(other)), kind)


def test_plant_part_agrees_with_controller_at_rest(kind, derivation):
    """At rest the plant and the controller see one actuator: the same piston position and
    dx/dq, the same force from the same pressures, the same chamber volumes."""
    if kind.plant is None:
        pytest.skip(f"{kind.name}: its plant is the generic rigid-body plant (Pinocchio; "
                    "tests/test_pinocchio_crosscheck.py) or a plant of its own")  # fmt: skip
    from vdc_compose.proof_terms import call, symbols_for

    sog = derivation.sog
    checked = 0
    for node in sog.nodes:
        if kind_of_node(node) is not kind:
            continue
        actuator, model = node.model, derivation.subsystem(node.name)
        limits = sog.link_of_joint(actuator.joint).joint.limits
        control = next(k for k in model.kernels if k.role == "control")
        part = kind.plant(actuator, PYTHON_MATH)
        d = {p.name: np.array(p.default) for p in model.params}
        for q in np.linspace(limits.lower, limits.upper, 7)[1:-1]:
            sym = symbols_for(control.function, node.name)
            values = {name: d.get(name, 0.0) for name in sym}
            values.update(q=q, dq=0.0, dq_r=1.0, ddq_r=0.0, tau_r=0.0, primed=0.0)
            values.update(p_a=12e6, p_b=8e6, p_s=20e6, p_t=0.0)
            out = call(control.function, {k: ca.DM(np.atleast_1d(v)) for k, v in values.items()})
            x, jacobian = part.position(q)
            assert float(out["x"]) == pytest.approx(x, rel=1e-12, abs=1e-12)
            assert float(out["dx_r"]) == pytest.approx(jacobian, rel=1e-12)
            assert float(out["f_p"]) == pytest.approx(part.area_a * 12e6 - part.area_b * 8e6, rel=1e-9)
            volume_a = float(d["dead_volume_a"][0] + d["area_a"][0] * x)
            volume_b = float(d["dead_volume_b"][0] + d["area_b"][0] * (d["stroke"][0] - x))
            assert part.dead_volume_a + part.flow_area_a * x == pytest.approx(volume_a, rel=1e-9)
            assert part.dead_volume_b + part.flow_area_b * (part.stroke - x) == pytest.approx(volume_b, rel=1e-9)
            checked += 1
    assert checked


def test_every_kind_has_an_example_variant():
    for kind in KINDS:
        assert example_path(kind).is_file()


@cache
def _controller(path: Path):
    from vdc_compose import Controller
    from vdc_compose.pipeline import compose
    from vdc_compose.runtime.build import cache_dir

    return Controller(compose(path, cache_dir() / "conformance").target)


def test_required_torques_match_pinocchio_rnea(kind, derivation):
    """With q_d = q, dq_d = dq, ddq_d = ddq the generated controller's tau_r is the arm's inverse
    dynamics: Pinocchio's RNEA on the URDF export (on example variants where that holds: fixed
    base, joint-space references, no tool, no passive joint, no environment cut)."""
    pytest.importorskip("pinocchio")
    from test_pinocchio_crosscheck import worst_relative_error

    from vdc_compose.urdf import to_urdf

    sog, variant = derivation.sog, derivation.sog.variant
    roles = {kind_of_node(node).role for node in sog.nodes}
    plain = (derivation.controller == "vdc" and not kind_of(variant.base).moving_base and variant.tool is None
             and kind_of(variant.reference).name == "joint_space_reference" and "environment" not in roles
             and not any(link.joint.passive for link in variant.links))  # fmt: skip
    if not plain:
        pytest.skip(f"{variant.name}: tau_r is not the arm's inverse dynamics alone (tests of its own)")
    controller = _controller(example_path(kind))
    controller.reset()
    assert worst_relative_error(controller, variant, to_urdf(variant), n=40) < 1e-8
