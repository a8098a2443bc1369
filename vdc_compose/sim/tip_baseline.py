"""P-I's baseline: proportional control of the arm tip, blind to the sway of the tool.

The tip is the pivot of the passive chain (the first passive joint on the path to the TCP),
or the TCP itself when there is none. Its position error maps to joint errors through the
weighted pseudo-inverse of the tip's position Jacobian over the actuated joints (P-I eqs.
27-29, the same redundancy resolution as the VDC reference law), and every valve gets
``u = sat(k_p e_q)`` of its joint, as ``ProportionalController`` does in joint space.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from vdc_compose.variant.format import Variant


class TipKinematics:
    """Positions and position Jacobians of the arm tip and of the TCP, from Pinocchio on the
    variant's URDF export; joints in the variant's order."""

    def __init__(self, variant: Variant):
        import pinocchio as pin

        from vdc_compose.urdf import to_urdf

        reference = variant.reference
        if getattr(reference, "kind", None) != "cartesian_tcp":
            raise ValueError(f"variant '{variant.name}' has no Cartesian TCP reference (reference.kind "
                             "cartesian_tcp); a tip controller needs its tcp_link and tcp_offset")  # fmt: skip
        self._pin = pin
        self.model = pin.buildModelFromXML(to_urdf(variant))
        self.data = self.model.createData()
        links = variant.links
        self.joint_names = [link.joint.name for link in links]
        self._q_index = [self.model.joints[self.model.getJointId(j)].idx_q for j in self.joint_names]
        self._v_index = [self.model.joints[self.model.getJointId(j)].idx_v for j in self.joint_names]
        self.active = [i for i, link in enumerate(links) if not link.joint.passive]
        self._tcp_frame = self.model.getFrameId(reference.tcp_link)
        self._tcp_offset = np.array(reference.tcp_offset, dtype=float)
        tcp_joint = self.model.frames[self._tcp_frame].parentJoint
        chain = set(self.model.supports[tcp_joint])  # joints from the root to the TCP's link
        passive = [i for i, link in enumerate(links) if link.joint.passive
                   and self.model.getJointId(link.joint.name) in chain]  # fmt: skip
        # the pivot of the tool: the first passive joint from the root (its origin is fixed
        # to the arm, whatever the passive joints' angles)
        self.pivot_joint = min(self.model.getJointId(self.joint_names[i]) for i in passive) if passive else None
        self.pivot_name = self.model.names[self.pivot_joint] if passive else None

    def chain(self) -> dict:
        """The kinematic chain to the tip as data for the C law (``kinematics.chain_data``)."""
        from vdc_compose.sim.kinematics import chain_data

        if self.pivot_joint is None:
            frame = self.model.frames[self._tcp_frame]
            return chain_data(self.model, self._q_index, frame.parentJoint, frame.placement.act(self._tcp_offset))
        return chain_data(self.model, self._q_index, self.pivot_joint, np.zeros(3))

    def _update(self, q: Sequence[float]) -> None:
        qq = np.zeros(self.model.nq)
        qq[self._q_index] = q
        self._pin.computeJointJacobians(self.model, self.data, qq)
        self._pin.updateFramePlacements(self.model, self.data)

    def _point(self, joint: int | None) -> tuple[np.ndarray, np.ndarray]:
        """Position and 3 x n position Jacobian (variant joint order) of the pivot of ``joint``,
        or of the TCP when ``joint`` is None."""
        pin = self._pin
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        if joint is None:
            placement = self.data.oMf[self._tcp_frame]
            jacobian = pin.getFrameJacobian(self.model, self.data, self._tcp_frame, world)
            position = placement.act(self._tcp_offset)
            lever = position - placement.translation
            linear = jacobian[:3] + np.cross(jacobian[3:], lever, axisa=0, axisc=0)  # v_p = v_o + w x (p - o)
        else:  # a joint's own origin: no lever
            jacobian = pin.getJointJacobian(self.model, self.data, joint, world)
            position = self.data.oMi[joint].translation.copy()
            linear = jacobian[:3]
        return position, linear[:, self._v_index]

    def tip(self, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """The tip's position and position Jacobian (3 x n) at ``q``."""
        self._update(q)
        return self._point(self.pivot_joint)

    def tcp(self, q: Sequence[float]) -> np.ndarray:
        """The TCP's position at ``q``."""
        self._update(q)
        return self._point(None)[0]


class TipProportionalController:
    """P control of the arm tip (P-I's baseline): the desired tip is the TCP reference minus
    the TCP's offset from the tip at the hanging rest ``rest_q``; the tip error goes to the
    actuated joints by ``J_W^+`` (P-I eq. 29) and to each valve by ``u = sat(k_p e_q)``.

    Called as ``ProportionalController``, ``(q, dq, pressures, x_d, dx_d, ddx_d)``, with the
    TCP's desired position, velocity and acceleration (base frame) in place of the joints'.
    """

    def __init__(self, variant: Variant, rest_q: Sequence[float], gains: Mapping[str, float] | None = None,
                 default_gain: float = 5.0, weights: Mapping[str, float] | None = None):  # fmt: skip
        self.kinematics = kin = TipKinematics(variant)
        names = kin.joint_names
        gains = dict(gains or {})
        for name in gains:
            if name not in names:
                raise ValueError(f"gain for '{name}', which is not a joint of variant '{variant.name}'")
        self.actuator_joint = [names.index(a.joint) for a in variant.actuators]
        self.gains = np.array([gains.get(a.joint, default_gain) for a in variant.actuators], dtype=float)
        weights = dict(variant.reference.weights if weights is None else weights)
        self.weights = np.array([weights.get(names[i], 1.0) for i in kin.active], dtype=float)
        self._w_inv = np.diag(1.0 / self.weights)
        tip, _ = kin.tip(rest_q)
        self.tcp_from_tip = kin.tcp(rest_q) - tip

    def joint_error(self, q: Sequence[float], x_d: Sequence[float]) -> np.ndarray:
        """The tip's position error mapped to the joints (zero on the passive ones), P-I eq. 28."""
        tip, jacobian = self.kinematics.tip(q)
        error = np.asarray(x_d, dtype=float) - self.tcp_from_tip - tip
        active = self.kinematics.active
        j = jacobian[:, active]
        w_inv = self._w_inv
        # J_W^+ = W^-1 J^T (J W^-1 J^T)^-1; lstsq for arms with fewer than three actuated
        # joints on the tip's path (a rank-deficient J W^-1 J^T)
        solution = np.linalg.lstsq(j @ w_inv @ j.T, error, rcond=1e-12)[0]
        out = np.zeros(len(q))
        out[active] = w_inv @ j.T @ solution
        return out

    def law_data(self) -> dict:
        """Everything the C law (sim/loop_block.c ``vdc_tip_law``, sim/block_loop.TipLaw)
        needs besides ``q`` and ``x_d``: the chain, weights, gains and the tip's offset."""
        kin = self.kinematics
        return {**kin.chain(), "n": len(kin.joint_names), "active": list(kin.active), "w_inv": 1.0 / self.weights,
                "tcp_from_tip": np.asarray(self.tcp_from_tip, dtype=float), "gains": self.gains,
                "joint_of": list(self.actuator_joint)}  # fmt: skip

    def __call__(self, q, dq, pressures, x_d, dx_d, ddx_d):
        error = self.joint_error(q, x_d)
        return np.clip(self.gains * error[self.actuator_joint], -1.0, 1.0), 0
