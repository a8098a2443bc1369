"""Floating base (thesis section 3.2.1, P-III): base motion in, inertial TCP references."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import VARIANTS, tcp_kernel_arguments, tcp_of_joint

from vdc_compose.pipeline import derive_variant

pin = pytest.importorskip("pinocchio")

FLOATING = VARIANTS / "hiab033_floating.yaml"


@pytest.fixture(scope="module")
def derivation():
    return derive_variant(FLOATING)


def tcp_call(derivation, q, dq, x_d, dx_d, ddx_d, velocity, acceleration, pose):
    f, args = tcp_kernel_arguments(derivation, {
        "q": q, "dq": dq, "x_d": x_d, "dx_d": dx_d, "ddx_d": ddx_d, "base_velocity": velocity,
        "base_acceleration": acceleration, "base_pose": pose})  # fmt: skip
    return [np.array(o).ravel() for o in f(*args)]


def base_frame_tcp(variant, q):
    return tcp_of_joint(variant, q, "tilt")


def rpy_matrix(rpy):
    return pin.rpy.rpyToMatrix(*rpy)


def test_required_velocity_cancels_the_base_induced_tcp_velocity(derivation):
    """Joints held, base moving, TCP reference = where the TCP is now, at rest: the
    required joint velocity makes the TCP stand still in the inertial frame."""
    variant = derivation.sog.variant
    rng = np.random.default_rng(9)
    for _ in range(20):
        q = np.array([rng.uniform(-1, 1), rng.uniform(0.0, 0.8), rng.uniform(-1.6, -0.8)])
        pose = np.r_[rng.normal(0, 0.1, 3), rng.normal(0, 0.05, 3)]  # a few degrees of roll/pitch
        velocity = np.r_[rng.normal(0, 0.05, 3), rng.normal(0, 0.05, 3)]
        x_b = base_frame_tcp(variant, q)
        rotation = rpy_matrix(pose[3:])
        x_inertial = pose[:3] + rotation @ x_b
        dq_r, _, x_model, _ = tcp_call(derivation, q, np.zeros(3), x_inertial, np.zeros(3), np.zeros(3),
                                       velocity, np.zeros(6), pose)  # fmt: skip
        np.testing.assert_allclose(x_model, x_inertial, atol=1e-12)
        jac = np.column_stack([(base_frame_tcp(variant, q + 1e-6 * e) - base_frame_tcp(variant, q - 1e-6 * e)) / 2e-6
                               for e in np.eye(3)])  # fmt: skip
        base_induced = velocity[:3] + np.cross(velocity[3:], x_b)
        tcp_velocity_inertial = rotation @ (base_induced + jac @ dq_r)
        assert np.abs(tcp_velocity_inertial).max() < 1e-7 * (1 + np.abs(base_induced).max())
        assert np.abs(dq_r).max() > 1e-4  # the base did move the TCP: compensation is not vacuous


def test_inertial_position_error_is_fed_back(derivation):
    """Base at rest: qdot_r drives the TCP towards x_d at rate Lambda, in inertial axes."""
    variant = derivation.sog.variant
    q = np.array([0.2, 0.4, -1.1])
    pose = np.array([0.5, -0.2, 0.1, 0.05, -0.03, 0.4])
    rotation = rpy_matrix(pose[3:])
    x_b = base_frame_tcp(variant, q)
    x_inertial = pose[:3] + rotation @ x_b
    error = np.array([0.01, -0.02, 0.005])
    dq_r = tcp_call(derivation, q, np.zeros(3), x_inertial + error, np.zeros(3), np.zeros(3), np.zeros(6),
                    np.zeros(6), pose)[0]  # fmt: skip
    jac = np.column_stack([(base_frame_tcp(variant, q + 1e-6 * e) - base_frame_tcp(variant, q - 1e-6 * e)) / 2e-6
                           for e in np.eye(3)])  # fmt: skip
    gain = variant.reference.gain
    np.testing.assert_allclose(rotation @ (jac @ dq_r), gain * error, rtol=1e-6, atol=1e-9)


def test_required_acceleration_is_the_time_derivative(derivation):
    """ddq_r along joint motion, reference motion and base motion (pose, velocity)."""
    rng = np.random.default_rng(10)
    h = 1e-6
    q, dq = np.array([0.1, 0.4, -1.1]), rng.normal(0, 0.1, 3)
    x_d, dx_d, ddx_d = np.array([2.0, 0.3, 1.5]), rng.normal(0, 0.1, 3), rng.normal(0, 0.3, 3)
    pose = np.array([0.1, 0.0, -0.05, 0.03, -0.02, 0.1])
    velocity, acceleration = rng.normal(0, 0.1, 6), rng.normal(0, 0.2, 6)

    def state(t):
        rotation = pin.rpy.rpyToMatrix(*pose[3:])  # URDF roll-pitch-yaw
        moved = rotation @ pin.exp3(velocity[3:] * t)  # body-frame angular velocity
        position = pose[:3] + rotation @ velocity[:3] * t
        return (q + dq * t, x_d + dx_d * t, dx_d + ddx_d * t, velocity + acceleration * t,
                np.r_[position, pin.rpy.matrixToRpy(moved)])

    def dq_r(t):
        qq, xd, dxd, vel, ps = state(t)
        return tcp_call(derivation, qq, dq, xd, dxd, ddx_d, vel, acceleration, ps)[0]

    analytic = tcp_call(derivation, q, dq, x_d, dx_d, ddx_d, velocity, acceleration, pose)[1]
    np.testing.assert_allclose(analytic, (dq_r(h) - dq_r(-h)) / (2 * h), rtol=1e-4, atol=1e-6)


def test_base_gravity_follows_the_platform_attitude(composed_variants):
    """Tilting the platform rotates gravity in the base frame: the slew joint then needs
    torque (it does not on a level base)."""
    from vdc_compose import Controller

    controller = Controller(composed_variants["hiab033_floating"])

    def slew_torque(roll):
        sensors = {n: 0.0 for n in controller.sensor_names}
        sensors.update({n: 8e6 for n in controller.sensor_names if n.startswith(("p_a.", "p_b."))})
        sensors.update({"p_s": 20e6, "q.lift": 0.3, "q.tilt": -1.0, "pose_base.roll": roll})
        refs = {n: 0.0 for n in controller.reference_names}
        controller.reset()
        return controller.step(sensors, refs)["tau_r.slew"]

    assert abs(slew_torque(0.0)) < 1e-6
    assert abs(slew_torque(0.1)) > 100.0
