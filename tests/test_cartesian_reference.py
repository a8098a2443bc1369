"""Cartesian TCP reference law (P-I eqs. 27-29) and the telescope (prismatic) module."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import VARIANTS, tcp_kernel_arguments, tcp_of_joint

from vdc_compose.pipeline import derive_variant

pin = pytest.importorskip("pinocchio")

TELESCOPE = VARIANTS / "hiab033_telescope.yaml"


@pytest.fixture(scope="module")
def derivation():
    return derive_variant(TELESCOPE)


def kernel_arguments(derivation, q, dq, x_d, dx_d, ddx_d):
    return tcp_kernel_arguments(derivation, {"q": q, "dq": dq, "x_d": x_d, "dx_d": dx_d, "ddx_d": ddx_d})


def pinocchio_tcp(variant, q):
    return tcp_of_joint(variant, q, "telescope")


def random_q(variant, rng):
    return np.array([rng.uniform(l.joint.limits.lower + 0.05, l.joint.limits.upper - 0.05) for l in variant.links])


def test_tcp_position_matches_pinocchio(derivation):
    rng = np.random.default_rng(1)
    variant = derivation.sog.variant
    for _ in range(20):
        q = random_q(variant, rng)
        f, args = kernel_arguments(derivation, q, np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(3))
        out = f(*args)
        np.testing.assert_allclose(np.array(out[2]).ravel(), pinocchio_tcp(variant, q), atol=1e-12)


def test_required_joint_velocity_is_the_weighted_pseudo_inverse(derivation):
    """At x_d = x: J qdot_r = xdot_d, and qdot_r minimises qdot^T W qdot (P-I eq. 29)."""
    rng = np.random.default_rng(2)
    variant = derivation.sog.variant
    weights = np.array([variant.reference.weights.get(l.joint.name, 1.0) for l in variant.links])
    for _ in range(20):
        q = random_q(variant, rng)
        f, args = kernel_arguments(derivation, q, np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(3))
        x = np.array(f(*args)[2]).ravel()
        # numerical Jacobian of the independent (Pinocchio) forward kinematics
        jac = np.column_stack([(pinocchio_tcp(variant, q + 1e-6 * e) - pinocchio_tcp(variant, q - 1e-6 * e)) / 2e-6
                               for e in np.eye(4)])  # fmt: skip
        dx_d = rng.normal(0, 0.3, 3)
        f, args = kernel_arguments(derivation, q, np.zeros(4), x, dx_d, np.zeros(3))
        dq_r = np.array(f(*args)[0]).ravel()
        np.testing.assert_allclose(jac @ dq_r, dx_d, rtol=1e-6, atol=1e-8)
        w_half = np.diag(weights**-0.5)
        expected = w_half @ np.linalg.pinv(jac @ w_half) @ dx_d
        np.testing.assert_allclose(dq_r, expected, rtol=1e-5, atol=1e-8)


def test_required_acceleration_is_the_time_derivative(derivation):
    """ddq_r (analytic, jtimes) equals a central difference of dq_r along the motion."""
    rng = np.random.default_rng(3)
    variant = derivation.sog.variant
    h = 1e-6
    for _ in range(10):
        q, dq = random_q(variant, rng), rng.normal(0, 0.2, 4)
        x_d, dx_d, ddx_d = rng.normal([2.5, 0.5, 1.5], 0.05), rng.normal(0, 0.2, 3), rng.normal(0, 0.5, 3)

        def dq_r(t, q=q, dq=dq, x_d=x_d, dx_d=dx_d, ddx_d=ddx_d):
            f, args = kernel_arguments(derivation, q + dq * t, dq, x_d + dx_d * t, dx_d + ddx_d * t, ddx_d)
            return np.array(f(*args)[0]).ravel()

        f, args = kernel_arguments(derivation, q, dq, x_d, dx_d, ddx_d)
        analytic = np.array(f(*args)[1]).ravel()
        numeric = (dq_r(h) - dq_r(-h)) / (2 * h)
        np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-6)


def test_singular_configuration_is_flagged_and_finite(derivation):
    f, args = kernel_arguments(derivation, np.zeros(4), np.zeros(4), np.zeros(3), np.ones(3), np.zeros(3))
    names = [f.name_in(i) for i in range(f.n_in())]
    args[names.index("tcp_singularity_floor")] = np.array([1e12])  # every configuration "singular"
    out = f(*args)
    assert float(out[3]) == 1.0
    assert np.all(np.isfinite(np.array(out[0]))) and np.all(np.isfinite(np.array(out[1])))


def test_telescope_joint_space_matches_rnea(tmp_path):
    """The telescope (prismatic) link against Pinocchio, with joint-space references so
    that V_r = V (the link kernels are the same whatever the reference law)."""
    from test_pinocchio_crosscheck import worst_relative_error

    from vdc_compose import Controller
    from vdc_compose.codegen.emit import emit
    from vdc_compose.codegen.writer import write_folder_atomically
    from vdc_compose.derive import derive
    from vdc_compose.kinds.references.joint_space import JointSpaceReference
    from vdc_compose.sog import build_sog
    from vdc_compose.urdf import to_urdf
    from vdc_compose.variant import load_variant

    variant = load_variant(TELESCOPE)
    joint_space = variant.model_copy(update={"reference": JointSpaceReference(), "name": "telescope_js"})
    target = tmp_path / "telescope_js"
    from vdc_compose.codegen.proof import render_certificate
    from vdc_compose.prove import prove

    derivation = derive(build_sog(joint_space))
    certificate = prove(derivation)
    assert certificate.proven
    write_folder_atomically(target, emit(derivation, render_certificate(certificate)))
    controller = Controller(target)
    assert worst_relative_error(controller, joint_space, to_urdf(joint_space), n=100) < 1e-8
