"""The passive-joint chain and tool object (P-I): grapple on the telescopic arm.

Checks the chain against Pinocchio (passive links and the tool with its payload), the
anti-sway reference law, the certificate's treatment of the passive ports and the
environment cut, and the refusals of broken grapple descriptions.
"""

from __future__ import annotations

import dataclasses
import re

import casadi as ca
import numpy as np
import pytest
from conftest import REPO, VARIANTS, tcp_kernel_arguments
from test_prove import failures, rewrite_output

from vdc_compose.kinds.model import Ref
from vdc_compose.pipeline import compose, derive_variant
from vdc_compose.prove import prove
from vdc_compose.variant import load_variant
from vdc_compose.variant.loader import VariantError

GRAPPLE = VARIANTS / "hiab033_grapple.yaml"
PASSIVE = ("sway_1", "sway_2")


@pytest.fixture
def derivation():
    return derive_variant(GRAPPLE)


def _variant_text(tmp_path, reference_block: str | None = None, edit=None) -> str:
    """The grapple variant as a file in ``tmp_path`` (includes made absolute)."""
    text = GRAPPLE.read_text().replace("include: modules/", f"include: {VARIANTS}/modules/")
    if reference_block is not None:
        text = text[: text.index("reference:")] + reference_block
    if edit is not None:
        text = edit(text)
    path = tmp_path / "hiab033_grapple.yaml"
    path.write_text(text)
    return path


# -- rigid-body dynamics of the chain against Pinocchio ------------------------------------


def test_passive_chain_and_tool_match_pinocchio_rnea(tmp_path):
    """Joint-space references with q_d = q, dq_d = dq, ddq_d = ddq on the arm give V_r = V
    there; the passive joints' required accelerations come from their force constraint
    (P-I eq. 46). Pinocchio, independently: the passive accelerations that make the passive
    torques vanish for the given arm accelerations (from CRBA and RNEA), then RNEA. The
    arm's tau_r must match, and the passive tau_r be zero."""
    pin = pytest.importorskip("pinocchio")
    from vdc_compose import Controller
    from vdc_compose.urdf import to_urdf

    path = _variant_text(tmp_path, "reference: {kind: joint_space}\n")
    target = compose(path, tmp_path / "out").target
    variant = load_variant(path)
    controller = Controller(target)
    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    joints = [link.joint for link in variant.links]
    index = [model.joints[model.getJointId(j.name)].idx_q for j in joints]
    passive = [i for i, j in enumerate(joints) if j.passive]
    active = [i for i, j in enumerate(joints) if not j.passive]
    rng = np.random.default_rng(7)
    worst, worst_passive = 0.0, 0.0
    for _ in range(60):
        q = np.array([rng.uniform(j.limits.lower, j.limits.upper) for j in joints])
        dq, ddq = rng.uniform(-1, 1, len(joints)), rng.uniform(-3, 3, len(joints))
        qq, vv = np.zeros(model.nq), np.zeros(model.nv)
        qq[index], vv[index] = q, dq
        mass = pin.crba(model, data, qq)[np.ix_(index, index)]
        mass = np.triu(mass) + np.triu(mass, 1).T
        aa = np.zeros(model.nv)
        aa[[index[i] for i in active]] = ddq[active]
        bias = pin.rnea(model, data, qq, vv, aa)[index]  # passive accelerations still zero
        ddq[passive] = np.linalg.solve(mass[np.ix_(passive, passive)], -bias[passive])
        sensors = {name: 5.0e6 for name in controller.sensor_names}
        sensors.update({"p_s": 20.0e6, "p_t": 0.0})
        references = {}
        for j, qi, dqi, ddqi in zip(joints, q, dq, ddq):
            sensors[f"q.{j.name}"], sensors[f"dq.{j.name}"] = qi, dqi
            if not j.passive:
                references.update({f"q_d.{j.name}": qi, f"dq_d.{j.name}": dqi, f"ddq_d.{j.name}": ddqi})
        out = controller.step(sensors, references)
        ours = np.array([out[f"tau_r.{j.name}"] for j in joints])
        aa[index] = ddq
        ref = pin.rnea(model, data, qq, vv, aa)[index]
        assert np.max(np.abs(ref[passive])) < 1e-6 * np.max(np.abs(ref))  # Pinocchio's own constraint
        scale = np.maximum(np.abs(ref[active]), 1e-6 * np.abs(ref).max())
        worst = max(worst, float(np.max(np.abs(ours[active] - ref[active]) / scale)))
        worst_passive = max(worst_passive, float(np.max(np.abs(ours[passive]))))
    assert worst < 1e-8
    assert worst_passive < 1e-9  # N m: the passive joints' required torque vanishes (P-I eq. 46)
    # The tool's mass is in the URDF as gripper + payload (fixed joint).
    total = sum(inertia.mass for inertia in model.inertias)
    expected = sum(link.inertial.mass for link in variant.links) + 90.0 + 150.0
    assert total == pytest.approx(expected)


def test_passive_required_torque_is_zero_at_random_states(tmp_path):
    """Issue 3: the required force about each passive joint axis is zero to 1e-9 in the
    generated code, at random sensor values, references and parameters-as-shipped."""
    from vdc_compose import Controller

    variant = load_variant(GRAPPLE)
    controller = Controller(REPO / "generated" / GRAPPLE.stem)
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(200):
        sensors = {n: rng.uniform(1e6, 19e6) for n in controller.sensor_names}
        sensors.update({"p_s": 20e6, "p_t": 0.0})
        for link in variant.links:
            lim = link.joint.limits
            sensors[f"q.{link.joint.name}"] = rng.uniform(lim.lower, lim.upper)
            sensors[f"dq.{link.joint.name}"] = rng.uniform(-1.5, 1.5)
        references = {n: rng.uniform(-2.0, 2.0) for n in controller.reference_names}
        out = controller.step(sensors, references)
        assert np.isfinite(out["tau_r.sway_1"]) and np.isfinite(out["tau_r.sway_2"])
        worst = max(worst, abs(out["tau_r.sway_1"]), abs(out["tau_r.sway_2"]))
    assert worst < 1e-9


# -- anti-sway reference law ---------------------------------------------------------------


def _tcp_call(derivation, q, dq, x_d, dx_d):
    f, args = tcp_kernel_arguments(derivation, {"q": q, "dq": dq, "x_d": x_d, "dx_d": dx_d, "ddx_d": np.zeros(3)})
    return {f.name_out(i): np.array(v).ravel() for i, v in enumerate(f.call(args))}


def _joint_positions(derivation):
    variant = derivation.sog.variant
    names = [link.joint.name for link in variant.links]
    q = np.array([0.3, 0.4, -1.1, 0.6, 0.0, 0.0])
    return names, q


def _hanging(q):
    """sway_1 that hangs the chain vertically for these arm angles (boom plane angle)."""
    q = q.copy()
    q[4] = -(q[1] + q[2])
    return q


def test_anti_sway_is_zero_when_the_grapple_hangs_still(derivation):
    names, q = _joint_positions(derivation)
    q = _hanging(q)
    at_rest = _tcp_call(derivation, q, np.zeros(6), np.zeros(3), np.zeros(3))
    # Reference at the model's own TCP, no desired motion: no required motion at all.
    still = _tcp_call(derivation, q, np.zeros(6), at_rest["tcp_position"], np.zeros(3))
    np.testing.assert_allclose(still["dq_r"], 0.0, atol=1e-12)


def test_anti_sway_moves_the_tip_towards_the_swinging_load(derivation):
    """Load swung ahead in the boom plane: the arm's required motion carries the tip after
    it (tip velocity along the load's horizontal offset), at the gain of P-I eq. 30."""
    from vdc_compose.kinds.references.tcp import tcp_position  # noqa: F401  (documented helper)

    names, q = _joint_positions(derivation)
    q = _hanging(q)
    rest = _tcp_call(derivation, q, np.zeros(6), np.zeros(3), np.zeros(3))["tcp_position"]
    swung = q.copy()
    swung[4] += 0.05  # about 2.9 deg of sway
    out = _tcp_call(derivation, swung, np.zeros(6), rest, np.zeros(3))
    offset = out["tcp_position"] - rest
    # Tip velocity from the arm's required joint velocities (finite-difference Jacobian of
    # the TCP over the actuated joints, passive ones frozen).
    eps = 1e-6
    tip_velocity = np.zeros(3)
    for k, i in enumerate([0, 1, 2, 3]):
        dq = np.zeros(6)
        q_plus = swung.copy()
        q_plus[i] += eps
        moved = _tcp_call(derivation, q_plus, dq, rest, np.zeros(3))["tcp_position"]
        tip_velocity += (moved - out["tcp_position"]) / eps * out["dq_r"][k]
    horizontal = offset.copy()
    horizontal[2] = 0.0
    gain, sway = derivation.sog.variant.reference.gain, derivation.sog.variant.reference.sway_gain
    # xdot_tip = Lambda (x_d - x) + lambda s; x - x_d = offset, s = horizontal offset.
    expected = -gain * offset + sway * horizontal
    np.testing.assert_allclose(tip_velocity, expected, rtol=1e-4, atol=1e-6)
    assert np.dot(tip_velocity, horizontal) > 0  # the tip follows the load


# -- the certificate -------------------------------------------------------------------------


def test_grapple_certificate_names_passive_cuts_and_the_environment(derivation):
    certificate = prove(derivation)
    assert certificate.proven, certificate.failures
    names = [r.name for r in certificate.identities]
    for joint in PASSIVE:
        assert any(f"cut vcp_{joint}" in n and "passive joint" in n for n in names)
    assert any("environment cut G_gripper is free space" in n for n in names)
    boundaries = [b for book in certificate.ledgers for b in book.boundary]
    assert any(b.startswith("G_gripper") for b in boundaries)
    assert certificate.seconds < 10.0


def _rewire(derivation, subsystem, role, argument, ref):
    model = derivation.subsystem(subsystem)
    index = next(i for i, k in enumerate(model.kernels) if k.role == role)
    kernel = model.kernels[index]
    names = [kernel.function.name_in(i) for i in range(kernel.function.n_in())]
    args = list(kernel.args)
    args[names.index(argument)] = ref
    kernels = list(model.kernels)
    kernels[index] = dataclasses.replace(kernel, args=tuple(args))
    return derivation.with_subsystem(model.replace(kernels=tuple(kernels)))


def test_refutes_passive_joint_with_non_zero_required_torque(derivation):
    """P-I eq. 31 as printed: the passive link's own V_r takes the anti-sway rate, so its
    port (qdot_r - qdot)(tau_r - 0) carries the required torque z^T F_r, which no actuator
    can deliver. The checker must refuse, naming the passive cut."""
    derivation = _rewire(derivation, "grapple_link1", "forward", "dq_r", Ref("buffer", "references", "dq_r_sway_1"))
    text = failures(prove(derivation))
    assert "cut vcp_sway_1" in text and "passive joint sway_1" in text
    assert "vcp_sway_2" not in text


def test_refutes_tool_with_environment_force_in_free_space(derivation):
    """A non-zero ^G F_r on a tool declared free-space has no assumption to stand on."""
    push = ca.DM([0.0, -200.0, 0.0, 0.0, 0.0, 0.0])
    derivation = rewrite_output(derivation, "gripper", "backward", "F_r", lambda o, s: o["F_r"] + push)
    text = failures(prove(derivation))
    assert "gripper: identity refuted: gripper: environment cut G_gripper is free space" in text


def test_refutes_dropped_placement_of_the_tool(derivation):
    derivation = rewrite_output(derivation, "gripper", "backward", "to_parent", lambda o, s: o["F_r"])
    assert "cut vcp_gripper" in failures(prove(derivation))


# -- refusals of broken descriptions ----------------------------------------------------------


def _refusal(tmp_path, edit) -> str:
    path = _variant_text(tmp_path, edit=edit)
    with pytest.raises(VariantError) as info:
        derive_variant(path)
    return str(info.value)


def test_tool_on_unknown_parent_is_refused(tmp_path):
    text = _refusal(tmp_path, lambda t: t.replace("tool: {include:", "tool: {parent: boom_tip, include:"))
    assert "tool.parent" in text and "boom_tip" in text


def test_actuator_on_passive_joint_is_refused(tmp_path):
    extra = ("  - include: " + str(VARIANTS) + "/modules/actuators/hiab033_tilt_cylinder.yaml\n"
             "    name: sway_cylinder\n    joint: sway_1\n")  # fmt: skip

    def edit(t):
        return t.replace("tool: {include:", extra + "tool: {include:")

    assert "declared passive" in _refusal(tmp_path, edit)


def test_weight_on_a_passive_joint_is_refused(tmp_path):
    text = _refusal(tmp_path, lambda t: re.sub(r"telescope: 4.0}", "telescope: 4.0, sway_1: 1.0}", t))
    assert "reference.weights.sway_1" in text and "not an actuated joint" in text


def test_payload_mass_must_not_be_negative(tmp_path):
    from vdc_compose.variant.loader import VariantError as Error

    path = _variant_text(tmp_path, edit=lambda t: t.replace("tool: {include: ", "tool: {payload: {mass: -1.0}, include: "))  # noqa: E501
    with pytest.raises(Error) as info:
        load_variant(path)
    assert "tool.payload.mass" in str(info.value)


# -- the anti-sway scenario --------------------------------------------------------------------


def test_anti_sway_scenario_holds_still_before_the_move(tmp_path):
    """Short run: the hanging rest is an equilibrium of plant and controller (nothing moves
    before the ramp starts at 1 s), and the metrics are all there."""
    from conftest import run_shipped_scenario

    variant = load_variant(GRAPPLE)
    result = run_shipped_scenario("anti_sway_1_8s", variant, REPO / "generated" / GRAPPLE.stem, duration_s=0.6)
    for name in ("anti_sway", "baseline"):
        trace = result.runs[name]
        assert np.max(np.abs(trace.q - trace.q[0])) < 2e-3
        assert np.all(np.isfinite(trace.u)) and np.max(np.abs(trace.u)) <= 1.0
        for metric in ("settling_time_s", "overshoot_m", "sway_peak_deg"):
            assert f"{metric}.{name}" in result.metrics
    assert "speedup" in result.metrics


# Both in the slow set (16 s each; .ci/run's golden step runs them): the default run closes
# the loop on the grapple in test_anti_sway_scenario_holds_still_before_the_move above.
@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["anti_sway_1_8s", "anti_sway_1_6s"])
def test_anti_sway_matches_golden_and_settles_at_least_twice_as_fast(tmp_path, scenario):
    """Issue 5 acceptance (P-I: 2 % settling 3 s vs 7.5 s for the 1.8 s ramp, 4 s vs 10.5 s
    for 1.6 s, about 2.5x), and the run matches tests/golden/<scenario> (``simulate --check``;
    about 10 s each with the compiled plant)."""
    import json
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "vdc_compose", "simulate", str(GRAPPLE), "--scenario", scenario,
         "-o", str(tmp_path / "out"), "--check"],
        cwd=VARIANTS.parent, capture_output=True, text=True, timeout=1800,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    metrics = json.loads((tmp_path / "out" / "summary.json").read_text())["metrics"]
    # P-I: anti-sway settles about 2.5x faster than the P tip baseline; the file's acceptance
    # (required by --check) holds the figures against P-I's 3 s / 7.5 s and 4 s / 10.5 s
    assert metrics["settling_time_s.anti_sway"] is not None
    assert metrics["speedup"] >= 2.0 and metrics["speedup_is_lower_bound"] == 0.0
    assert metrics["settling_time_s.anti_sway"] < metrics["settling_time_s.anti_sway_pi_gain"]


def test_golden_comparison_of_a_metric_that_did_not_happen():
    """A never-settled run has a null settling time: null against null agrees, null
    against a number (either way) is a regression."""
    from vdc_compose.sim.golden import compare_metrics

    assert compare_metrics({"settling_time_s.baseline": None}, {"settling_time_s.baseline": None}) == []
    assert compare_metrics({"settling_time_s.baseline": None}, {"settling_time_s.baseline": float("inf")}) == []
    (problem,) = compare_metrics({"settling_time_s.baseline": None}, {"settling_time_s.baseline": 7.5})
    assert "golden None, now 7.5" in problem
    assert compare_metrics({"settling_time_s.anti_sway": 6.9}, {"settling_time_s.anti_sway": None})
