"""Spatial algebra of VDC: skew matrices, rotations and the force/velocity transform U.

Conventions (VDC_NOTES section 1): velocities are ``V = [v; w]`` (linear first) and
forces ``F = [f; m]``, both expressed in the frame they belong to.
"""

from __future__ import annotations

import casadi as ca


def skew(r: ca.SX) -> ca.SX:
    """Matrix ``(r x)`` with ``skew(r) @ a == cross(r, a)``."""
    return ca.vertcat(
        ca.horzcat(0, -r[2], r[1]),
        ca.horzcat(r[2], 0, -r[0]),
        ca.horzcat(-r[1], r[0], 0),
    )


def rot_x(a: ca.SX) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def rot_y(a: ca.SX) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def rot_z(a: ca.SX) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def rot_axis_angle(axis, angle: ca.SX) -> ca.SX:
    """Rotation by ``angle`` about the unit vector ``axis`` (Rodrigues' formula)."""
    k = skew(ca.SX(ca.DM(axis)))
    return ca.SX.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def rot_rpy(rpy) -> ca.SX:
    """URDF convention: fixed-axis roll about x, then pitch about y, then yaw about z."""
    return rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0])


def u_matrix(rotation: ca.SX, offset: ca.SX) -> ca.SX:
    """``^A U_B`` for frames A and B on one rigid body (VDC_NOTES section 1, P-I eq. 1).

    ``rotation = ^A R_B`` and ``offset = ^A r_AB`` (origin of B seen from A, in A).
    Forces map as ``^A F = ^A U_B ^B F`` and velocities as ``^B V = ^A U_B^T ^A V``.
    """
    zero = ca.SX.zeros(3, 3)
    return ca.vertcat(
        ca.horzcat(rotation, zero),
        ca.horzcat(skew(offset) @ rotation, rotation),
    )


def velocity_to_child(rotation, offset, velocity):
    """``U^T V`` without forming U: ``[R^T (v + w x r); R^T w]`` (P-I eq. 1)."""
    v, w = velocity[0:3], velocity[3:6]
    return ca.vertcat(rotation.T @ (v + ca.cross(w, offset)), rotation.T @ w)


def force_to_parent(rotation, offset, force):
    """``U F`` without forming U: ``[R f; r x (R f) + R m]`` (P-I eq. 1)."""
    f = rotation @ force[0:3]
    return ca.vertcat(f, ca.cross(offset, f) + rotation @ force[3:6])
