"""P-I's baseline, the proportional tip controller (sim/tip_baseline.py): the tip it feeds
back, the map of the tip error to the joints (P-I eqs. 27-29), its blindness to the sway,
and the valve commands."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import VARIANTS

from vdc_compose.sim.tip_baseline import TipKinematics, TipProportionalController
from vdc_compose.variant import load_variant

GRAPPLE = VARIANTS / "hiab033_grapple.yaml"
TELESCOPE = VARIANTS / "hiab033_telescope.yaml"


@pytest.fixture(scope="module")
def grapple():
    variant = load_variant(GRAPPLE)
    rest = np.array([0.0, 0.8, -1.7, 0.3, 0.9, 0.0])  # sway_1 near the level of the tip
    return variant, rest


def test_the_tip_is_the_pivot_of_the_passive_chain(grapple):
    """The tip is the first passive joint's origin: it does not move with the passive
    joints, and the finite-difference Jacobian of its position matches the one returned."""
    variant, rest = grapple
    kin = TipKinematics(variant)
    assert kin.pivot_name == "sway_1"
    tip, jacobian = kin.tip(rest)
    swayed = rest.copy()
    swayed[4:] += [0.3, -0.2]
    assert np.allclose(kin.tip(swayed)[0], tip, atol=1e-12)
    assert not np.allclose(kin.tcp(swayed), kin.tcp(rest), atol=1e-3)
    for i in range(len(rest)):
        step = np.zeros(len(rest))
        step[i] = 1e-7
        assert np.allclose((kin.tip(rest + step)[0] - tip) / 1e-7, jacobian[:, i], atol=1e-5)
    assert np.allclose(jacobian[:, 4:], 0.0)


def test_without_passive_joints_the_tip_is_the_tcp():
    variant = load_variant(TELESCOPE)
    kin = TipKinematics(variant)
    q = np.array([0.1, 0.5, -1.0, 0.2])
    assert kin.pivot_name is None
    tip, jacobian = kin.tip(q)
    assert np.allclose(tip, kin.tcp(q))
    for i in range(len(q)):
        step = np.zeros(len(q))
        step[i] = 1e-7
        assert np.allclose((kin.tcp(q + step) - tip) / 1e-7, jacobian[:, i], atol=1e-5)


def test_tip_error_maps_to_joints_by_the_weighted_pseudo_inverse(grapple):
    """e_q = W^-1 J^T (J W^-1 J^T)^-1 e_x (P-I eq. 29): J e_q = e_x, the passive joints get
    nothing, and a heavier weight moves its joint less (the least-norm solution)."""
    variant, rest = grapple
    controller = TipProportionalController(variant, rest)
    x_rest = controller.kinematics.tcp(rest)
    error = np.array([0.01, 0.004, -0.006])
    e_q = controller.joint_error(rest, x_rest + error)
    _, jacobian = controller.kinematics.tip(rest)
    assert np.allclose(jacobian @ e_q, error, atol=1e-12)
    assert np.all(e_q[4:] == 0.0)
    w = controller.weights
    assert np.isclose(e_q[:4] @ np.diag(w) @ e_q[:4], min_norm(jacobian[:, :4], w, error))
    heavy = TipProportionalController(variant, rest, weights={"telescope": 400.0})
    assert abs(heavy.joint_error(rest, x_rest + error)[3]) < 0.2 * abs(e_q[3])


def min_norm(jacobian, weights, error) -> float:
    """Smallest W-norm of joint errors that produce ``error``, by an independent route (QR of
    the scaled Jacobian)."""
    scale = np.diag(1 / np.sqrt(weights))
    y = np.linalg.lstsq(jacobian @ scale, error, rcond=None)[0]
    return float(y @ y)


def test_controller_is_blind_to_the_sway_and_still_at_rest(grapple):
    """At the hanging rest with the reference on the TCP, every valve is closed; swinging
    the passive joints changes nothing (P-I's baseline has no anti-sway)."""
    variant, rest = grapple
    controller = TipProportionalController(variant, rest, {"lift": 4.0})
    x_rest = controller.kinematics.tcp(rest)
    u, status = controller(rest, np.zeros(6), np.zeros(8), x_rest, np.zeros(3), np.zeros(3))
    assert status == 0 and np.allclose(u, 0.0, atol=1e-12)
    swayed = rest.copy()
    swayed[4] += 0.2
    x_d = x_rest + np.array([0.02, 0.0, 0.01])
    u1, _ = controller(rest, np.zeros(6), np.zeros(8), x_d, np.zeros(3), np.zeros(3))
    u2, _ = controller(swayed, np.ones(6), np.zeros(8), x_d, np.zeros(3), np.zeros(3))
    assert np.allclose(u1, u2, atol=1e-12) and np.any(np.abs(u1) > 1e-3)


def test_valve_commands_are_gain_times_joint_error_saturated(grapple):
    variant, rest = grapple
    gains = {"lift": 3.0, "tilt": 7.0, "telescope": 11.0}
    controller = TipProportionalController(variant, rest, gains, default_gain=2.0)
    x_rest = controller.kinematics.tcp(rest)
    x_d = x_rest + np.array([0.01, 0.002, 0.003])
    e_q = controller.joint_error(rest, x_d)
    u, _ = controller(rest, np.zeros(6), np.zeros(8), x_d, np.zeros(3), np.zeros(3))
    expected = {"slew": 2.0 * e_q[0], "lift": 3.0 * e_q[1], "tilt": 7.0 * e_q[2], "telescope": 11.0 * e_q[3]}
    assert np.allclose(u, [expected[a.joint] for a in variant.actuators])
    far, _ = controller(rest, np.zeros(6), np.zeros(8), x_rest + np.array([5.0, 0.0, 0.0]), np.zeros(3), np.zeros(3))
    assert np.max(np.abs(far)) == 1.0


def test_unknown_joint_in_gains_and_joint_space_variant_are_refused(grapple):
    variant, rest = grapple
    with pytest.raises(ValueError, match="'boom'"):
        TipProportionalController(variant, rest, {"boom": 1.0})
    with pytest.raises(ValueError, match="cartesian_tcp"):
        TipKinematics(load_variant(VARIANTS / "hiab033_arm.yaml"))
