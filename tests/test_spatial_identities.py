"""Identities of the spatial algebra and the rigid-body model on random inputs (P-I eqs. 1-4)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from vdc_compose.symbolic.rigid_body import (
    SpatialInertia,
    coriolis_matrix,
    dynamics_rhs,
    inertial_parameters,
    mass_matrix,
    newton_euler,
    regressor,
    regressor_transpose,
)
from vdc_compose.symbolic.spatial import rot_rpy, skew, u_matrix

RNG = np.random.default_rng(20261214)


def random_rotation() -> np.ndarray:
    return np.array(rot_rpy(ca.DM(RNG.uniform(-np.pi, np.pi, 3))))


def random_body():
    a = RNG.normal(size=(3, 3))
    inertia = a @ a.T + 0.5 * np.eye(3)
    return RNG.uniform(1, 300), RNG.uniform(-1, 1, 3), inertia


def numeric(expr, *values):
    syms = ca.symvar(expr)
    return np.array(ca.Function("f", syms, [expr])(*values)) if syms else np.array(ca.DM(expr))


@pytest.mark.parametrize("trial", range(50))
def test_u_transform_preserves_power(trial):
    rotation, offset = random_rotation(), RNG.normal(size=3)
    u = np.array(ca.DM(u_matrix(ca.SX(ca.DM(rotation)), ca.SX(ca.DM(offset)))))
    velocity_a, force_b = RNG.normal(size=6), RNG.normal(size=6)
    velocity_b = u.T @ velocity_a
    force_a = u @ force_b
    assert velocity_a @ force_a == pytest.approx(velocity_b @ force_b, rel=1e-12, abs=1e-12)


def test_u_transform_is_rigid_motion():
    """^B V = U^T ^A V is the velocity of B's origin: v_B = R^T (v_A + w_A x r)."""
    rotation, offset = random_rotation(), RNG.normal(size=3)
    u = np.array(ca.DM(u_matrix(ca.SX(ca.DM(rotation)), ca.SX(ca.DM(offset)))))
    v, w = RNG.normal(size=3), RNG.normal(size=3)
    vb = u.T @ np.concatenate([v, w])
    np.testing.assert_allclose(vb[:3], rotation.T @ (v + np.cross(w, offset)), atol=1e-12)
    np.testing.assert_allclose(vb[3:], rotation.T @ w, atol=1e-12)


@pytest.mark.parametrize("trial", range(30))
def test_coriolis_matrix_is_skew_symmetric(trial):
    theta = inertial_parameters(*random_body())
    omega = RNG.normal(size=3)
    c = np.array(ca.DM(coriolis_matrix(SpatialInertia.from_theta(ca.DM(theta)), ca.DM(omega))))
    x = RNG.normal(size=6)
    assert abs(x @ c @ x) < 1e-10 * (1 + np.abs(c).max())
    np.testing.assert_allclose(c, -c.T, atol=1e-10)


def test_skew_matches_cross_product():
    r, a = RNG.normal(size=3), RNG.normal(size=3)
    np.testing.assert_allclose(np.array(ca.DM(skew(ca.DM(r)))) @ a, np.cross(r, a), atol=1e-14)


@pytest.mark.parametrize("trial", range(30))
def test_regressor_reproduces_dynamics(trial):
    """Y theta == M dV_r/dt + C V_r + G with the Jacobian-derived Y (no hand-typed table)."""
    vr, dvr, omega, g = (ca.SX.sym(n, k) for n, k in (("vr", 6), ("dvr", 6), ("w", 3), ("g", 3)))
    y = regressor(vr, dvr, omega, g)
    assert y.shape == (6, 13)
    theta = inertial_parameters(*random_body())
    values = [RNG.normal(size=6), RNG.normal(size=6), RNG.normal(size=3), np.array([0, 0, 9.81])]
    y_num = np.array(ca.Function("y", [vr, dvr, omega, g], [y])(*values))
    body = SpatialInertia.from_theta(ca.DM(theta))
    m = np.array(ca.DM(mass_matrix(body)))
    c = np.array(ca.DM(coriolis_matrix(body, ca.DM(values[2]))))
    gv = np.concatenate([theta[0] * values[3], np.cross(theta[1:4], values[3])])
    expected = m @ values[1] + c @ values[0] + gv
    np.testing.assert_allclose(y_num @ theta, expected, rtol=1e-12, atol=1e-9)


def test_mass_matrix_matches_physical_inertia():
    """M is the spatial inertia at the origin: positive definite, I_A = I_c - m (r x)^2."""
    mass, com, inertia = random_body()
    body = SpatialInertia.from_theta(ca.DM(inertial_parameters(mass, com, inertia)))
    m = np.array(ca.DM(mass_matrix(body)))
    rx = np.array(ca.DM(skew(ca.DM(com))))
    np.testing.assert_allclose(m[3:, 3:], inertia - mass * rx @ rx, rtol=1e-12, atol=1e-12)
    assert np.linalg.eigvalsh(m).min() > 0


def test_regressor_refuses_nonlinear_model(monkeypatch):
    """The linearity check in regressor() is live: a model cubic in theta is refused."""
    import vdc_compose.symbolic.rigid_body as rb

    original = rb.dynamics_rhs

    def cubic(theta, *args):
        return original(theta, *args) + theta[0] ** 2

    monkeypatch.setattr(rb, "dynamics_rhs", cubic)
    v = ca.SX.sym("v", 6)
    with pytest.raises(AssertionError, match="not linear"):
        rb.regressor(v, v, v[3:], v[:3])


def test_dynamics_rhs_is_newton_euler_of_a_point_mass():
    """A point mass at r: force m (a + alpha x r + w x (w x r)) + m g, checked by hand."""
    mass, com = 2.0, np.array([0.3, -0.1, 0.2])
    theta = inertial_parameters(mass, com, np.eye(3) * 1e-9)
    v, w = RNG.normal(size=3), RNG.normal(size=3)
    dv, dw = RNG.normal(size=3), RNG.normal(size=3)
    g = np.array([0, 0, 9.81])
    out = numeric(dynamics_rhs(ca.DM(theta), ca.DM(np.r_[v, w]), ca.DM(np.r_[dv, dw]), ca.DM(w), ca.DM(g)))
    # Body-frame coordinates: acceleration of the point = dv + w x v + dw x r + w x (w x r).
    acc = dv + np.cross(w, v) + np.cross(dw, com) + np.cross(w, np.cross(w, com))
    np.testing.assert_allclose(out[:3].ravel(), mass * (acc + g), rtol=1e-9)
    np.testing.assert_allclose(out[3:].ravel(), np.cross(com, mass * (acc + g)), rtol=1e-6, atol=1e-8)


def _rigid_body_inputs():
    vr, dvr, omega, g = (ca.SX.sym(n, k) for n, k in (("vr", 6), ("dvr", 6), ("w", 3), ("g", 3)))
    values = [RNG.normal(size=6), RNG.normal(size=6), RNG.normal(size=3), RNG.normal(size=3) * 9.81]
    return (vr, dvr, omega, g), values


@pytest.mark.parametrize("trial", range(30))
def test_newton_euler_form_equals_the_matrix_form(trial):
    """The kernels' cross-product evaluation == M dV/dt + C(w) V + G (the prover's reference),
    with V_r and w independent (the required and the measured angular velocity differ)."""
    syms, values = _rigid_body_inputs()
    theta = ca.SX.sym("theta", 13)
    theta_value = inertial_parameters(*random_body()) * RNG.uniform(0.5, 2, 13)  # off the physical set too
    fn = ca.Function("f", [*syms, theta], [newton_euler(theta, *syms), dynamics_rhs(theta, *syms)])
    cheap, reference = (np.array(x).ravel() for x in fn(*values, theta_value))
    np.testing.assert_allclose(cheap, reference, rtol=1e-12, atol=1e-10 * np.abs(reference).max())


@pytest.mark.parametrize("trial", range(20))
def test_regressor_transpose_equals_the_regressor_product(trial):
    """Y^T e through the Newton-Euler form's gradient == the Jacobian-derived 6x13 Y, transposed."""
    syms, values = _rigid_body_inputs()
    error = ca.SX.sym("e", 6)
    fn = ca.Function("s", [*syms, error], [regressor_transpose(*syms, error), regressor(*syms).T @ error])
    cheap, reference = (np.array(x).ravel() for x in fn(*values, RNG.normal(size=6)))
    np.testing.assert_allclose(cheap, reference, rtol=1e-12, atol=1e-12 * np.abs(reference).max())


def test_newton_euler_form_costs_fewer_operations_than_the_regressor_product():
    syms, _ = _rigid_body_inputs()
    theta, error = ca.SX.sym("theta", 13), ca.SX.sym("e", 6)

    def operations(expr, *inputs):
        fn = ca.Function("f", list(inputs), [expr])
        return fn.n_instructions() - fn.nnz_in() - fn.nnz_out()

    product = operations(regressor(*syms) @ theta, *syms, theta)
    assert operations(newton_euler(theta, *syms), *syms, theta) < 0.6 * product
    transpose = operations(regressor(*syms).T @ error, *syms, error)
    assert operations(regressor_transpose(*syms, error), *syms, error) < 0.6 * transpose


def test_regressor_transpose_refuses_nonlinear_model(monkeypatch):
    """Its linearity check is live: a Newton-Euler form quadratic in theta is refused."""
    import vdc_compose.symbolic.rigid_body as rb

    original = rb.newton_euler
    monkeypatch.setattr(rb, "newton_euler", lambda theta, *args: original(theta, *args) + theta[0] ** 2)
    v = ca.SX.sym("v", 6)
    with pytest.raises(AssertionError, match="not linear"):
        rb.regressor_transpose(v, v, v[3:], v[:3], v)
