"""The generated controller's required torques against Pinocchio's RNEA on the URDF export.

With q_d = q, dq_d = dq, ddq_d = ddq and nominal parameters, V_r = V and dV_r/dt = dV/dt,
so tau_r must be the inverse dynamics of the arm, gravity included.
"""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from vdc_compose.codegen.rnea import rnea_function  # noqa: E402
from vdc_compose.urdf import to_urdf  # noqa: E402

N_STATES = 120


def pinocchio_model(urdf_text: str):
    model = pin.buildModelFromXML(urdf_text)
    return model, model.createData()


def random_states(variant, rng, n):
    joints = [link.joint for link in variant.links]
    for _ in range(n):
        q = np.array([rng.uniform(j.limits.lower, j.limits.upper) for j in joints])
        yield q, rng.uniform(-1.0, 1.0, len(joints)), rng.uniform(-3.0, 3.0, len(joints))


def controller_torques(controller, variant, q, dq, ddq):
    sensors = {name: 5.0e6 for name in controller.sensor_names}
    sensors.update({"p_s": 20.0e6, "p_t": 0.0})
    references = {}
    for link, qi, dqi, ddqi in zip(variant.links, q, dq, ddq):
        j = link.joint.name
        sensors[f"q.{j}"], sensors[f"dq.{j}"] = qi, dqi
        references.update({f"q_d.{j}": qi, f"dq_d.{j}": dqi, f"ddq_d.{j}": ddqi})
    out = controller.step(sensors, references)
    return np.array([out[f"tau_r.{link.joint.name}"] for link in variant.links])


def pinocchio_torques(model, data, variant, q, dq, ddq):
    index = [model.joints[model.getJointId(link.joint.name)].idx_q for link in variant.links]
    qq, vv, aa = (np.zeros(model.nq) for _ in range(3))
    qq[index], vv[index], aa[index] = q, dq, ddq
    return pin.rnea(model, data, qq, vv, aa)[index]


def worst_relative_error(controller, variant, urdf_text, n=N_STATES, seed=1):
    model, data = pinocchio_model(urdf_text)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for q, dq, ddq in random_states(variant, rng, n):
        ours = controller_torques(controller, variant, q, dq, ddq)
        ref = pinocchio_torques(model, data, variant, q, dq, ddq)
        scale = np.maximum(np.abs(ref), 1e-6 * np.abs(ref).max())
        worst = max(worst, float(np.max(np.abs(ours - ref) / scale)))
    return worst


def test_urdf_loads_with_yaml_names(arm_variant):
    model, _ = pinocchio_model(to_urdf(arm_variant))
    assert list(model.names)[1:] == [link.joint.name for link in arm_variant.links]
    for link in arm_variant.links:
        inertia = model.inertias[model.getJointId(link.joint.name)]
        assert inertia.mass == pytest.approx(link.inertial.mass)
        np.testing.assert_allclose(inertia.lever, link.inertial.com)


def test_generated_controller_matches_rnea(arm_controller, arm_variant):
    arm_controller.reset()
    assert worst_relative_error(arm_controller, arm_variant, to_urdf(arm_variant)) < 1e-8


def test_crosscheck_detects_a_wrong_model(arm_controller, arm_variant):
    """The comparison is live: a URDF with a 10 % heavier lift boom is told apart."""
    wrong = arm_variant.model_copy(deep=True)
    links = list(wrong.links)
    lift = links[1]
    heavier = lift.inertial.model_copy(update={"mass": lift.inertial.mass * 1.1})
    links[1] = lift.model_copy(update={"inertial": heavier})
    wrong = wrong.model_copy(update={"links": tuple(links)})
    arm_controller.reset()
    assert worst_relative_error(arm_controller, arm_variant, to_urdf(wrong), n=20) > 1e-3


def test_bench_rnea_matches_pinocchio(arm_derivation, arm_variant):
    """The generated RNEA used as the bench reference is itself correct inverse dynamics."""
    f = rnea_function(arm_derivation)
    model, data = pinocchio_model(to_urdf(arm_variant))
    rng = np.random.default_rng(7)
    for q, dq, ddq in random_states(arm_variant, rng, 50):
        ours = np.array(f(q, dq, ddq)).ravel()
        np.testing.assert_allclose(ours, pinocchio_torques(model, data, arm_variant, q, dq, ddq),
                                   rtol=1e-10, atol=1e-8)  # fmt: skip


def test_float_build_tracks_double(arm_generated, arm_variant):
    from vdc_compose import Controller

    single = Controller(arm_generated, real="float")
    model_text = to_urdf(arm_variant)
    assert worst_relative_error(single, arm_variant, model_text, n=30) < 1e-3


def test_parametric_bench_rnea_matches_pinocchio(arm_derivation, arm_variant):
    f = rnea_function(arm_derivation, parametric=True)
    links = arm_derivation.sog.links_root_to_leaf()
    params = {m.name: {p.name: p.default for p in m.params} for m in arm_derivation.subsystems}
    theta = np.concatenate([params[link.name]["theta"] for link in links])
    rotation = np.concatenate([params[link.name]["origin_rotation"] for link in links])
    translation = np.concatenate([params[link.name]["origin_translation"] for link in links])
    gravity = np.array(params[arm_variant.base.name]["gravity"])
    model, data = pinocchio_model(to_urdf(arm_variant))
    rng = np.random.default_rng(8)
    for q, dq, ddq in random_states(arm_variant, rng, 30):
        ours = np.array(f(q, dq, ddq, theta, rotation, translation, gravity)).ravel()
        np.testing.assert_allclose(ours, pinocchio_torques(model, data, arm_variant, q, dq, ddq),
                                   rtol=1e-10, atol=1e-8)  # fmt: skip
