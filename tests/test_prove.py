"""The stability certificate: shipped variants are proven, and seeded faults are refuted.

Each mutation injects one fault into a derivation (a kernel output rewritten) or into the
graph, and the checker must refute it, naming the right term.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import casadi as ca
import pytest
from conftest import FLAGSHIP, REPO, VARIANTS

from vdc_compose.codegen.proof import render_certificate
from vdc_compose.pipeline import ProofRefuted, compose, derive_variant
from vdc_compose.proof_terms import call, symbols_for
from vdc_compose.prove import prove
from vdc_compose.sog.graph import Cut, Node


@pytest.fixture
def derivation():
    return derive_variant(FLAGSHIP)  # a mutation returns a new derivation (the models are frozen)


def rewrite_output(derivation, subsystem, role, output, change):
    """The derivation with ``output`` of a kernel replaced by ``change(outputs, inputs)`` (a seeded fault)."""
    model = derivation.subsystem(subsystem)
    index = next(i for i, k in enumerate(model.kernels) if k.role == role)
    kernel = model.kernels[index]
    f = kernel.function
    sym = symbols_for(f, "mutant")
    out = call(f, sym)
    out[output] = change(out, sym)
    names_in = [f.name_in(i) for i in range(f.n_in())]
    names_out = [f.name_out(i) for i in range(f.n_out())]
    mutant = ca.Function(f.name(), [sym[n] for n in names_in], [out[n] for n in names_out], names_in, names_out)
    kernels = list(model.kernels)
    kernels[index] = dataclasses.replace(kernel, function=mutant)
    return derivation.with_subsystem(model.replace(kernels=tuple(kernels)))


def set_default(derivation, subsystem, name, value):
    model = derivation.subsystem(subsystem)
    i = next(i for i, p in enumerate(model.params) if p.name == name)
    params = list(model.params)
    params[i] = dataclasses.replace(params[i], default=tuple(value))  # keeps what init requires
    return derivation.with_subsystem(model.replace(params=tuple(params)))


def failures(certificate):
    assert not certificate.proven and certificate.refuted
    refuted = [r for r in certificate.identities if not r.passed]
    # every refuted identity is refuted by an exact nonzero value, never by a float tolerance
    assert all(r.decision == "refuted" and "nonzero" in r.witness for r in refuted), \
        [(r.name, r.method) for r in refuted]  # fmt: skip
    return "\n".join(certificate.failures)


@pytest.mark.parametrize("variant", sorted(VARIANTS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_variant_is_proven(variant):
    certificate = prove(derive_variant(variant))
    assert not certificate.refuted, certificate.failures
    # decided exactly, but for an identity its ledger marks approximate (hsea's sharp spring)
    assert [r.name for r in certificate.float_tests if "tanh saturation" not in r.reason] == []
    assert certificate.status == ("CHECKED" if certificate.float_tests else "PROVEN")
    assert certificate.identities and all(r.passed for r in certificate.identities)
    assert all(c.passed and len(c.partners) == 2 for c in certificate.cuts)


def test_proof_md_names_every_cut_with_two_partners(arm_generated):
    text = (arm_generated / "proof.md").read_text()
    assert "PROVEN" in text
    for cut in ("vcp_slew", "vcp_lift", "vcp_tilt", "port_slew", "port_lift", "port_tilt"):
        line = next(line for line in text.splitlines() if line.startswith(f"| {cut} |"))
        assert line.count("p[") == 2 or line.count("port[") == 2
        assert "cancels" in line


# -- seeded faults in the derivation -------------------------------------------------


def test_refutes_flipped_sign_in_force_propagation(derivation):
    derivation = rewrite_output(derivation, "lift_boom", "backward", "to_parent", lambda o, s: -o["to_parent"])
    text = failures(prove(derivation))
    assert "cut vcp_lift" in text and "p[vcp_lift]" in text
    assert "vcp_tilt" not in text


def test_refutes_dropped_u_transform(derivation):
    derivation = rewrite_output(derivation, "tilt_boom", "backward", "to_parent", lambda o, s: o["F_r"])
    assert "cut vcp_tilt" in failures(prove(derivation))


def test_refutes_wrong_frame_at_one_cut(derivation):
    from vdc_compose.symbolic.spatial import force_to_parent

    def shifted(o, s):
        in_joint_frame = force_to_parent(ca.reshape(s["joint_rotation"], 3, 3), ca.DM.zeros(3), o["F_r"])
        wrong_origin = s["origin_translation"] + ca.DM([0.2, 0.0, 0.0])
        return force_to_parent(ca.reshape(s["origin_rotation"], 3, 3), wrong_origin, in_joint_frame)

    derivation = rewrite_output(derivation, "tilt_boom", "backward", "to_parent", shifted)
    text = failures(prove(derivation))
    assert "cut vcp_tilt" in text and "vcp_lift" not in text


def test_refutes_negative_gain_on_one_body(derivation):
    derivation = set_default(derivation, "lift_boom", "velocity_gain", (5.0, 5.0, -5.0, 5.0, 5.0, 5.0))
    assert "lift_boom: K_A positive definite" in failures(prove(derivation))


def test_refutes_inverted_adaptation_bounds(derivation):
    model = derivation.subsystem("tilt_boom")
    lower, upper = model.param("theta_lower").default, model.param("theta_upper").default
    derivation = set_default(derivation, "tilt_boom", "theta_lower", upper)
    derivation = set_default(derivation, "tilt_boom", "theta_upper", lower)
    assert "tilt_boom: theta projection bounds" in failures(prove(derivation))


def test_refutes_inverted_friction_bounds(derivation):
    model = derivation.subsystem("lift_cylinder")
    lower, upper = model.param("friction_lower").default, model.param("friction_upper").default
    derivation = set_default(derivation, "lift_cylinder", "friction_lower", upper)
    derivation = set_default(derivation, "lift_cylinder", "friction_upper", lower)
    assert "lift_cylinder: friction projection bounds" in failures(prove(derivation))


def test_refutes_missing_velocity_feedback_in_required_force(derivation):
    derivation = rewrite_output(derivation, "column", "forward", "F_star_r",
                   lambda o, s: o["F_star_r"] - s["velocity_gain"] * (o["V_r"] - o["V"]))  # fmt: skip
    assert "column: F*_r = Y theta_hat + K (V_r - V)" in failures(prove(derivation))


def test_refutes_wrong_sign_of_adaptation_law(derivation):
    derivation = rewrite_output(derivation, "lift_boom", "adapt", "theta_next",
                   lambda o, s: 2 * s["theta"] - o["theta_next"])  # fmt: skip
    assert "lift_boom: adaptation s = Y^T (V_r - V)" in failures(prove(derivation))


def test_refutes_adaptation_without_projection(derivation):
    derivation = rewrite_output(derivation, "lift_cylinder", "adapt_cylinder", "theta_next",
                   lambda o, s: s["theta"] + s["rate_dt"] * 1e3)  # fmt: skip
    assert "lift_cylinder: projection keeps cylinder within its bounds" in failures(prove(derivation))


def test_refutes_transmission_that_is_not_power_preserving(derivation):
    # f_cr = tau J instead of tau / J: the port no longer equals the piston power
    derivation = rewrite_output(derivation, "lift_cylinder", "control", "f_pr",
                   lambda o, s: o["f_pr"] * 1.05)  # fmt: skip
    assert "lift_cylinder: transmission is power preserving" in failures(prove(derivation))


def test_refutes_wrong_valve_inverse(derivation):
    derivation = rewrite_output(derivation, "tilt_cylinder", "control", "u", lambda o, s: 0.8 * o["u"])
    assert "tilt_cylinder: valve inverse realises u_fd" in failures(prove(derivation))


# -- seeded faults in the graph ------------------------------------------------------


def test_refutes_missing_actuator_lemma(derivation):
    sog = derivation.sog
    broken = dataclasses.replace(
        sog,
        nodes=tuple(n for n in sog.nodes if n.name != "lift_cylinder"),
        cuts=tuple(c for c in sog.cuts if c.name != "port_lift"),
    )
    text = failures(prove(derivation, broken))
    assert "port_lift" in text and "no actuator lemma closes it" in text


def test_refutes_cut_with_two_drivers(derivation):
    sog = derivation.sog
    twin = Node("lift_cylinder_twin", "actuator", sog.node("lift_cylinder").model)
    extra = Cut("port_lift", "port", "lift_cylinder_twin", "lift_boom", "joint_lift", "lift")
    broken = dataclasses.replace(sog, nodes=(*sog.nodes, twin), cuts=(*sog.cuts, extra))
    assert "port_lift: two drivers" in failures(prove(derivation, broken))


def test_refutes_loop_in_the_sog(derivation):
    sog = derivation.sog
    cuts = [c for c in sog.cuts if c.name != "vcp_lift"]
    cuts.append(Cut("vcp_lift", "vcp", "tilt_boom", "lift_boom", "B_lift", "lift"))
    text = failures(prove(derivation, dataclasses.replace(sog, cuts=tuple(cuts))))
    assert "loop in the SOG" in text and "lift_boom" in text and "tilt_boom" in text


def test_refutes_a_subsystem_with_two_driven_cuts(derivation):
    sog = derivation.sog
    extra = Cut("vcp_extra", "vcp", "base", "tilt_boom", "B_extra", "tilt")
    text = failures(prove(derivation, dataclasses.replace(sog, cuts=(*sog.cuts, extra))))
    assert "tilt_boom: driven by 2 cuts" in text


def test_refutes_a_dangling_cut(derivation):
    sog = derivation.sog
    extra = Cut("vcp_ghost", "vcp", "tilt_boom", "ghost_link", "B_ghost", "ghost")
    assert "vcp_ghost: dangling cut" in failures(prove(derivation, dataclasses.replace(sog, cuts=(*sog.cuts, extra))))


# -- compose refuses a refuted variant --------------------------------------------------


def test_compose_refuses_refuted_variant_and_writes_nothing(tmp_path, monkeypatch):
    import vdc_compose.kinds.rigid_link as rigid_link

    # kinematics that forget the lever arm of the joint placement (w x r)
    original = rigid_link.velocity_to_child
    monkeypatch.setattr(rigid_link, "velocity_to_child", lambda r, p, v: original(r, 0 * p, v))
    with pytest.raises(ProofRefuted) as refused:
        compose(FLAGSHIP, tmp_path)
    assert "cut vcp_" in str(refused.value)
    assert list(Path(tmp_path).iterdir()) == []


def test_cli_compose_refuted_exits_1_naming_the_term(tmp_path):
    script = (
        "import sys, vdc_compose.kinds.rigid_link as r\n"
        "o = r.velocity_to_child\n"
        "r.velocity_to_child = lambda R, p, V: o(R, 0 * p, V)\n"
        "from vdc_compose.cli import main\n"
        "sys.argv = ['vdc-compose'] + sys.argv[1:]\n"
        "main()\n"
    )
    result = subprocess.run([sys.executable, "-c", script, "compose", str(FLAGSHIP), "-o", str(tmp_path / "out")],
                            cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 1
    assert "REFUTED" in result.stderr and "cut vcp_lift" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_cli_prove_exit_codes(tmp_path):
    ok = subprocess.run([sys.executable, "-m", "vdc_compose", "prove", str(FLAGSHIP)], cwd=REPO,
                        capture_output=True, text=True)  # fmt: skip
    assert ok.returncode == 0 and "PROVEN" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "vdc_compose", "prove", str(tmp_path / "none.yaml")], cwd=REPO,
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode == 2 and "does not exist" in bad.stderr


def test_refuted_certificate_renders_its_failures(derivation):
    derivation = set_default(derivation, "lift_boom", "velocity_gain", (-1.0,) * 6)
    text = render_certificate(prove(derivation))
    assert "REFUTED" in text and "## Failures" in text and "K_A positive definite" in text


def test_synthetic_chain_is_proven():
    """The smallest scaling chain composes and proves (the larger ones run in CI's regeneration)."""
    certificate = prove(derive_variant(REPO / "variants" / "synthetic" / "chain_06.yaml"))
    assert certificate.proven, certificate.failures
    assert sum(1 for c in certificate.cuts if c.kind == "port") == 6


# -- exact decisions (issue 18) ---------------------------------------------------------


def test_flagship_identities_are_all_decided_exactly_below_2_to_the_minus_100():
    certificate = prove(derive_variant(FLAGSHIP))
    assert certificate.status == "PROVEN" and not certificate.float_tests
    for r in certificate.identities:
        assert r.decision in ("structural", "randomized", "branches"), (r.name, r.method)
        if r.decision != "structural":
            assert r.log2_bound is not None and r.log2_bound < -100, (r.name, r.log2_bound)
            assert "P(false holds) < 2^-" in r.method and "degree <= " in r.method


@pytest.mark.parametrize(("subsystem", "role", "output", "identity"), [
    ("column", "forward", "F_star_r", "column: F*_r = Y theta_hat + K (V_r - V)"),
    ("lift_boom", "backward", "to_parent", "cut vcp_lift"),
])  # fmt: skip
def test_refutes_a_residual_planted_at_1e_12_relative(derivation, subsystem, role, output, identity):
    # today's relative tolerance of 1e-9 passes this; the exact decision does not
    derivation = rewrite_output(derivation, subsystem, role, output, lambda o, s: o[output] * (1 + 1e-12))
    certificate = prove(derivation)
    text = failures(certificate)
    assert identity in text and "nonzero over Q" in text
    (refuted,) = [r for r in certificate.identities if not r.passed]
    assert refuted.worst < 1e-9  # the floating-point residual is below today's tolerance


# slow: proves chain_24 (18 s wall); tests/test_exact.py checks a fault in one of two identical
# identities in the default run
@pytest.mark.slow
def test_a_fault_in_one_of_24_identical_links_is_refuted_there_only():
    # the prover shares the structure of exact passes between identities with the same
    # instruction list (exact._plan); a planted 1e-12 in link_13 changes its list, so it is decided anew
    chain = derive_variant(REPO / "variants" / "synthetic" / "chain_24.yaml")
    chain = rewrite_output(chain, "link_13", "forward", "F_star_r", lambda o, s: o["F_star_r"] * (1 + 1e-12))
    certificate = prove(chain)
    text = failures(certificate)
    (refuted,) = [r for r in certificate.identities if not r.passed]
    assert refuted.subsystem == "link_13" and refuted.name.startswith("link_13: F*_r = Y theta_hat")
    assert "nonzero over Q" in text
    assert sum(1 for r in certificate.identities if r.name.endswith("(P-II eq. 27)")) == 24


def test_a_checked_certificate_composes_and_says_so(tmp_path, monkeypatch):
    import vdc_compose.exact as exact_module

    original = exact_module.decide_at

    def undecided_for_the_force_pass(function, samples, seed, plans=None):
        if "force_pass" in function.name():
            return exact_module.Verdict("undecided", reason="planted: no exact method")
        return original(function, samples, seed, plans)

    monkeypatch.setattr(exact_module, "decide_at", undecided_for_the_force_pass)
    result = compose(FLAGSHIP, tmp_path, force=True)
    assert result.certificate.status == "CHECKED" and not result.certificate.refuted
    text = (result.target / "proof.md").read_text()
    assert text.startswith("# Stability certificate of hiab033_arm: CHECKED")
    assert "3 floating-point test" in text and "planted: no exact method" in text


def test_cli_prove_json_reports_each_decision():
    import json

    done = subprocess.run([sys.executable, "-m", "vdc_compose", "prove", str(FLAGSHIP), "--json"], cwd=REPO,
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["status"] == "proven" and report["proven"] and not report["refuted"]
    assert sum(report["counts"].values()) == len(report["identities"]) == 31  # 3 cylinders x 3 projections
    assert report["counts"]["float"] == 0 and report["counts"]["structural"] == 1
    decisions = {i["decision"] for i in report["identities"]}
    assert decisions <= {"structural", "randomized", "branches"}
    assert all(i["log2_false_holds_bound"] < -100 for i in report["identities"] if i["decision"] != "structural")


def test_proof_md_counts_the_decisions(arm_generated):
    text = (arm_generated / "proof.md").read_text()
    assert "Identities: 31; 1 exact structural zero;" in text and "0 floating-point test." in text
    assert "randomized, 200 points, relative tolerance" not in text


def test_cli_compose_of_a_checked_certificate_says_so(tmp_path):
    done = subprocess.run([sys.executable, "-m", "vdc_compose", "compose", str(REPO / "variants" / "hsea_1dof.yaml"),
                           "-o", str(tmp_path)], cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "certificate CHECKED, not PROVEN: 1 identity decided by a floating-point test only" in done.stderr
    assert (tmp_path / "hsea_1dof" / "proof.md").read_text().startswith("# Stability certificate of hsea_1dof: CHECKED")
