"""Symbolic forward dynamics of a fixed-base tree for the compiled plant (CasADi SX).

Derived here, from the Pinocchio model the Python plant integrates (same URDF export,
same mass scaling), and independently of the controller's VDC kernels: a recursive
Newton-Euler pass (Featherstone, ch. 5, classical-acceleration form, body frames) gives
the bias forces ``b = RNEA(q, dq, 0)``, the mass matrix column by column
``M e_j = RNEA(q, 0, e_j)`` without gravity, and ``ddq = M^-1 (tau - b)`` by an explicit
Cholesky factorisation (n <= 7, so unrolled in the expression). Tests compare the
result with Pinocchio's ABA (tests/test_compiled_plant.py).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

# Pinocchio joint kinds we can express: short name -> (revolute?, axis)
_AXIS_JOINTS = {
    "JointModelRX": (True, (1.0, 0.0, 0.0)),
    "JointModelRY": (True, (0.0, 1.0, 0.0)),
    "JointModelRZ": (True, (0.0, 0.0, 1.0)),
    "JointModelPX": (False, (1.0, 0.0, 0.0)),
    "JointModelPY": (False, (0.0, 1.0, 0.0)),
    "JointModelPZ": (False, (0.0, 0.0, 1.0)),
}


def _joint_kind(joint) -> tuple[bool, np.ndarray]:
    name = joint.shortname()
    if name in _AXIS_JOINTS:
        revolute, axis = _AXIS_JOINTS[name]
        return revolute, np.array(axis)
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        return name.startswith("JointModelRevolute"), np.array(joint.extract().axis, dtype=float)
    raise NotImplementedError(f"compiled plant: no symbolic model for Pinocchio joint {name}")


def _constant(path, value: float) -> float:
    """The tape of a tree with its numbers as constants."""
    return float(value)


def _sx(values) -> ca.SX:
    """A vector (list) or matrix (list of rows) of floats and SX scalars as one SX."""
    if isinstance(values[0], list):
        return ca.vertcat(*[ca.horzcat(*[ca.SX(v) for v in row]) for row in values])
    return ca.vertcat(*[ca.SX(v) for v in values])


def _skew(v) -> ca.SX:
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def _axis_rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues: rotation by ``angle`` about the unit ``axis``."""
    k = ca.DM(_skew(ca.DM(axis)))
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


class TreeDynamics:
    """The tree of a Pinocchio ``Model`` (one-DOF joints only) as symbolic RNEA / ABA-equivalent."""

    def __init__(self, model, tape=None, inertias=None, payload=None):
        """Read the tree of ``model``; its numbers (masses, first moments, inertias, joint
        placements, gravity) through ``tape`` (sim/compiled_plant.py ``Tape``: symbols of the
        plant's parameter vector, or floats), as constants when ``tape`` is None. ``inertias``
        replace the model's (per joint id); ``payload = (body, mass, point)`` adds a point mass
        at ``point`` (the body's joint frame) to body ``body`` (joint id - 1)."""
        tape = tape or _constant
        inertias = model.inertias if inertias is None else inertias
        self.nv = model.nv
        if model.nq != model.nv:
            raise NotImplementedError("compiled plant: joints with nq != nv (free-flyer, spherical) are not modelled")
        self.gravity = [tape(("gravity", k), float(g)) for k, g in enumerate(model.gravity.linear)]
        self.joints = []
        for i in range(1, model.njoints):
            joint = model.joints[i]
            if joint.nv != 1:
                raise NotImplementedError(f"compiled plant: joint {model.names[i]} has {joint.nv} DOF")
            revolute, axis = _joint_kind(joint)
            placement = model.jointPlacements[i]
            inertia = inertias[i]
            c = np.array(inertia.lever)
            m = float(inertia.mass)
            inertia_origin = np.array(inertia.inertia) - m * (np.array(_skew(ca.DM(c))) @ np.array(_skew(ca.DM(c))))
            body = ("body", i)
            rotation = np.array(placement.rotation)
            self.joints.append({
                "parent": int(model.parents[i]) - 1, "index": joint.idx_v, "revolute": revolute, "axis": axis,
                "rotation": [[tape((*body, "rotation", r, k), rotation[r, k]) for k in range(3)] for r in range(3)],
                "translation": [tape((*body, "translation", k), v) for k, v in enumerate(placement.translation)],
                "mass": tape((*body, "mass"), m),
                "first_moment": [tape((*body, "first_moment", k), v) for k, v in enumerate(m * c)],
                "inertia_origin": [[tape((*body, "inertia_origin", *sorted((r, k))), inertia_origin[r, k])
                                    for k in range(3)] for r in range(3)],
            })  # fmt: skip
        if payload is not None:
            self._carry(*payload)

    def _carry(self, body_index: int, mass, point) -> None:
        """A point mass ``mass`` at ``point`` on a body: its mass, first moment and inertia about
        the joint origin grow by ``m``, ``m c`` and ``m (|c|^2 I - c c^T)``."""
        body = self.joints[body_index]
        body["mass"] = body["mass"] + mass
        body["first_moment"] = [f + mass * c for f, c in zip(body["first_moment"], point)]
        square = sum(c * c for c in point)
        inertia = body["inertia_origin"]
        body["inertia_origin"] = [[value + mass * ((square if r == k else 0.0) - point[r] * point[k])
                                   for k, value in enumerate(row)] for r, row in enumerate(inertia)]  # fmt: skip

    def topology(self) -> list:
        """What the expressions' structure depends on besides the numbers: per joint its
        parent, velocity index, kind and axis."""
        return [(j["parent"], j["index"], j["revolute"], [float(a) for a in j["axis"]]) for j in self.joints]

    def fixed_base(self) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Base angular velocity, angular and linear acceleration of a fixed base, with
        gravity as an upward acceleration of the base."""
        return ca.SX.zeros(3), ca.SX.zeros(3), -_sx(self.gravity)

    def rnea(self, q, dq, ddq, base=None) -> ca.SX:
        """Joint forces ``tau = M(q) ddq + C(q, dq) dq + g(q)`` (Pinocchio's ``rnea``) with
        the base moving as ``base = (omega, alpha, classical linear acceleration incl. -g)``
        in base coordinates; ``base=None``: fixed base."""
        w_0, al_0, a_0 = self.fixed_base() if base is None else base
        w_, al_, a_, rot, pos, f_, n_ = [], [], [], [], [], [], []
        for body in self.joints:
            p_id = body["parent"]
            w_p, al_p, a_p = (w_0, al_0, a_0) if p_id < 0 else (w_[p_id], al_[p_id], a_[p_id])
            i = body["index"]
            axis = ca.DM(body["axis"])
            r0, p0 = _sx(body["rotation"]), _sx(body["translation"])
            if body["revolute"]:
                r, p = r0 @ _axis_rotation(body["axis"], q[i]), p0
            else:
                r, p = r0, p0 + r0 @ axis * q[i]
            w = r.T @ w_p
            al = r.T @ al_p
            a = r.T @ (a_p + ca.cross(al_p, p) + ca.cross(w_p, ca.cross(w_p, p)))
            if body["revolute"]:
                al = al + ca.cross(w, axis * dq[i]) + axis * ddq[i]
                w = w + axis * dq[i]
            else:
                a = a + 2 * ca.cross(w, axis * dq[i]) + axis * ddq[i]
            m, mc, io = ca.SX(body["mass"]), _sx(body["first_moment"]), _sx(body["inertia_origin"])
            w_.append(w)
            al_.append(al)
            a_.append(a)
            rot.append(r)
            pos.append(p)
            f_.append(m * a + ca.cross(al, mc) + ca.cross(w, ca.cross(w, mc)))
            n_.append(io @ al + ca.cross(w, io @ w) + ca.cross(mc, a))
        tau = [None] * self.nv
        for k in reversed(range(len(self.joints))):
            body = self.joints[k]
            axis = ca.DM(body["axis"])
            tau[body["index"]] = ca.dot(axis, n_[k] if body["revolute"] else f_[k])
            p_id = body["parent"]
            if p_id >= 0:
                rf = rot[k] @ f_[k]
                f_[p_id] = f_[p_id] + rf
                n_[p_id] = n_[p_id] + rot[k] @ n_[k] + ca.cross(pos[k], rf)
        return ca.vertcat(*tau)

    def mass_matrix(self, q) -> ca.SX:
        zero = ca.SX.zeros(self.nv)
        at_rest = (ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(3))  # no gravity, no base motion
        columns = [self.rnea(q, zero, ca.SX(ca.DM.eye(self.nv)[:, j]), at_rest) for j in range(self.nv)]
        m = ca.horzcat(*columns)
        return 0.5 * (m + m.T)  # symmetric to rounding

    def forward_dynamics(self, q, dq, tau, base=None) -> ca.SX:
        """``ddq = M(q)^-1 (tau - b(q, dq))`` (what Pinocchio's ``aba`` returns); with a
        moving ``base`` (see ``rnea``), ``b`` includes the base's motion (``M_ab a_base``)."""
        bias = self.rnea(q, dq, ca.SX.zeros(self.nv), base)
        return cholesky_solve(self.mass_matrix(q), tau - bias)


def cholesky_solve(m: ca.SX, rhs: ca.SX) -> ca.SX:
    """Solve ``m x = rhs`` for a symmetric positive definite ``m`` by ``L L^T``, unrolled."""
    n = m.shape[0]
    lower = [[None] * n for _ in range(n)]
    for j in range(n):
        diagonal = m[j, j] - sum((lower[j][k] ** 2 for k in range(j)), ca.SX(0))
        lower[j][j] = ca.sqrt(diagonal)
        for i in range(j + 1, n):
            off = m[i, j] - sum((lower[i][k] * lower[j][k] for k in range(j)), ca.SX(0))
            lower[i][j] = off / lower[j][j]
    y = [None] * n
    for i in range(n):
        y[i] = (rhs[i] - sum((lower[i][k] * y[k] for k in range(i)), ca.SX(0))) / lower[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((lower[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / lower[i][i]
    return ca.vertcat(*x)
