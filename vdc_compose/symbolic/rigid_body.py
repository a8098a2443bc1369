"""Rigid-body dynamics in the body's own frame and its 13-parameter regressor.

``M dV/dt + C(w) V + G = F*`` (VDC_NOTES section 2, P-I eqs. 2-4). The regressor is
derived symbolically as the Jacobian of the right-hand side written in the 13 inertial
parameters, never typed by hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from vdc_compose.symbolic.spatial import skew

N_INERTIAL = 13
INERTIAL_PARAMETER_NAMES = (
    "m", "m_rx", "m_ry", "m_rz", "m_rx2", "m_ry2", "m_rz2",
    "m_rxry_minus_Ixy", "m_rxrz_minus_Ixz", "m_ryrz_minus_Iyz", "Ixx", "Iyy", "Izz",
)  # fmt: skip


def inertial_parameters(mass: float, com, inertia_com) -> np.ndarray:
    """The 13-vector theta_A of VDC_NOTES section 2 from mass, COM and inertia about COM."""
    r = np.asarray(com, dtype=float)
    i = np.asarray(inertia_com, dtype=float)
    m = float(mass)
    return np.array([
        m, m * r[0], m * r[1], m * r[2], m * r[0] ** 2, m * r[1] ** 2, m * r[2] ** 2,
        m * r[0] * r[1] - i[0, 1], m * r[0] * r[2] - i[0, 2], m * r[1] * r[2] - i[1, 2],
        i[0, 0], i[1, 1], i[2, 2],
    ])  # fmt: skip


@dataclass(frozen=True)
class SpatialInertia:
    """Mass, first moment ``m r`` and inertia about the frame origin, all linear in theta."""

    mass: ca.SX
    first_moment: ca.SX
    inertia_origin: ca.SX

    @staticmethod
    def from_theta(theta: ca.SX) -> SpatialInertia:
        # I_A = I_c - m (r x)^2; its entries are sums of theta elements (VDC_NOTES sec. 2).
        ixx = theta[10] + theta[5] + theta[6]
        iyy = theta[11] + theta[4] + theta[6]
        izz = theta[12] + theta[4] + theta[5]
        ixy, ixz, iyz = -theta[7], -theta[8], -theta[9]
        inertia = ca.vertcat(
            ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz)
        )
        return SpatialInertia(theta[0], theta[1:4], inertia)


def mass_matrix(body: SpatialInertia) -> ca.SX:
    mr = skew(body.first_moment)
    return ca.vertcat(
        ca.horzcat(body.mass * ca.SX.eye(3), -mr),
        ca.horzcat(mr, body.inertia_origin),
    )


def coriolis_matrix(body: SpatialInertia, omega: ca.SX) -> ca.SX:
    """Skew-symmetric C_A(w) with ``C_A V`` the velocity-product terms of Newton-Euler.

    Written with the first moment ``c = m r`` and the inertia about the origin I_A so it
    is linear in theta: ``C = [[m (w x), -(w x)(c x)], [(c x)(w x), I_A (w x) + (w x) I_A]]``.
    VDC_NOTES section 2 (marked CHECK) adds ``-m (r x)(w x)(r x)`` to the lower-right block;
    that term is cubic in r, hence not linear in theta, and breaks agreement with RNEA, so
    it is left out here (the Pinocchio cross-check in tests/ decides).
    """
    w = skew(omega)
    c = skew(body.first_moment)
    ia = body.inertia_origin
    return ca.vertcat(
        ca.horzcat(body.mass * w, -w @ c),
        ca.horzcat(c @ w, ia @ w + w @ ia),
    )


def gravity_vector(body: SpatialInertia, gravity_up: ca.SX) -> ca.SX:
    """``G_A = [m g_A; (m r) x g_A]`` with ``g_A`` the upward gravity vector in frame A."""
    return ca.vertcat(body.mass * gravity_up, ca.cross(body.first_moment, gravity_up))


def dynamics_rhs(theta: ca.SX, velocity: ca.SX, acceleration: ca.SX, omega: ca.SX,
                 gravity_up: ca.SX) -> ca.SX:
    """``M dV/dt + C(w) V + G`` for a body with parameters theta (P-I eq. 3)."""
    body = SpatialInertia.from_theta(theta)
    return (
        mass_matrix(body) @ acceleration
        + coriolis_matrix(body, omega) @ velocity
        + gravity_vector(body, gravity_up)
    )


def newton_euler(theta: ca.SX, velocity: ca.SX, acceleration: ca.SX, omega: ca.SX,
                 gravity_up: ca.SX) -> ca.SX:
    """``M dV/dt + C(w) V + G`` as ``dynamics_rhs``, evaluated with cross products.

    What the kernels compute (the matrix form above stays the prover's reference, so the
    identity ``F*_r = Y theta + K (V_r - V)`` compares two independent evaluations). With
    ``V = [v; w_r]``, ``dV/dt = [dv; dw]``, the measured angular velocity ``w``, the first
    moment ``c = m r`` and the inertia about the origin ``I_A`` (P-I eqs. 2-3, VDC_NOTES
    section 2), the rows of ``M dV/dt + C(w) V + G`` are

        f = m a - c x dw - w x (c x w_r),           a = dv + w x v + g_up
        n = c x a + I_A (dw + w x w_r) + w x (I_A w_r)

    126 operations against 228 for the regressor product ``Y theta``.
    """
    body = SpatialInertia.from_theta(theta)
    mass, moment, inertia = body.mass, body.first_moment, body.inertia_origin
    v, w_r = velocity[0:3], velocity[3:6]
    dv, dw = acceleration[0:3], acceleration[3:6]
    a = dv + ca.cross(omega, v) + gravity_up
    force = mass * a - ca.cross(moment, dw) - ca.cross(omega, ca.cross(moment, w_r))
    torque = ca.cross(moment, a) + inertia @ (dw + ca.cross(omega, w_r)) + ca.cross(omega, inertia @ w_r)
    return ca.vertcat(force, torque)


def regressor_transpose(velocity: ca.SX, acceleration: ca.SX, omega: ca.SX, gravity_up: ca.SX,
                        error: ca.SX) -> ca.SX:
    """``Y_A^T e`` without forming ``Y_A`` (the adaptation's ``s``, P-II eq. 30).

    The gradient of ``e^T (Y theta)`` with respect to theta, taken through ``newton_euler``
    (reverse mode): 109 operations against 208 for the 6x13 product.
    """
    theta = ca.SX.sym("theta", N_INERTIAL)
    s = ca.gradient(ca.dot(error, newton_euler(theta, velocity, acceleration, omega, gravity_up)), theta)
    if ca.depends_on(s, theta):  # a modelling slip would make the right-hand side nonlinear
        raise AssertionError("rigid-body right-hand side is not linear in theta")
    return s


def regressor(velocity: ca.SX, acceleration: ca.SX, omega: ca.SX, gravity_up: ca.SX) -> ca.SX:
    """The 6x13 Y_A with ``Y_A theta = M dV_r/dt + C(w) V_r + G`` (P-I eq. 4).

    Obtained as the Jacobian of the right-hand side with respect to theta; since the
    right-hand side is linear in theta the Jacobian does not depend on it.
    """
    theta = ca.SX.sym("theta", N_INERTIAL)
    rhs = dynamics_rhs(theta, velocity, acceleration, omega, gravity_up)
    y = ca.jacobian(rhs, theta)
    if ca.depends_on(y, theta):  # a modelling slip would make the regressor nonlinear
        raise AssertionError("rigid-body right-hand side is not linear in theta")
    return y
