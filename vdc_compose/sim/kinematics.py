"""TCP kinematics of a variant for scenarios: forward kinematics of a TCP point (Pinocchio on
the variant's URDF), the hanging rest of passive joints, and inverse kinematics by Newton's
method with a finite-difference Jacobian (start poses and TCP waypoints)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from vdc_compose.variant.format import Variant

AXES = ("x", "y", "z")


def chain_data(model, q_index: Sequence[int], point_joint: int, point) -> dict:
    """A point on joint ``point_joint`` of a Pinocchio ``model`` (``point`` in that joint's
    frame) as data for the C forward kinematics (sim/loop_block.c ``tip_law``): per model
    joint (Pinocchio's order, parents first) its parent, variant joint (``q_index``: the
    model's ``idx_q`` of every variant joint), kind, axis and placement, and whether it
    moves the point."""
    from vdc_compose.sim.forward_dynamics import _joint_kind

    if model.nq != len(q_index) or model.nv != model.nq:
        raise NotImplementedError("the C kinematics take one-DOF joints, one per variant joint")
    by_q = {idx: j for j, idx in enumerate(q_index)}
    support = set(model.supports[point_joint])
    rows = {key: [] for key in ("parent", "q_index", "revolute", "axis", "rotation", "translation", "support")}
    for i in range(1, model.njoints):
        revolute, axis = _joint_kind(model.joints[i])
        placement = model.jointPlacements[i]
        rows["parent"].append(int(model.parents[i]) - 1)
        rows["q_index"].append(by_q[model.joints[i].idx_q])
        rows["revolute"].append(int(revolute))
        rows["axis"].append(np.asarray(axis, dtype=float))
        rows["rotation"].append(np.asarray(placement.rotation, dtype=float).ravel())
        rows["translation"].append(np.asarray(placement.translation, dtype=float))
        rows["support"].append(int(i in support))
    return {**rows, "n": len(q_index), "point_joint": point_joint - 1, "point": np.asarray(point, dtype=float)}


@dataclass(frozen=True)
class TcpKinematics:
    """A TCP point (``offset`` in the frame of ``link``) of ``variant``; joint vectors in the
    variant's link order."""

    variant: Variant
    link: str
    offset: tuple[float, float, float]

    @cached_property
    def _model(self):
        import pinocchio as pin

        from vdc_compose.urdf import to_urdf

        model = pin.buildModelFromXML(to_urdf(self.variant))
        index = [model.joints[model.getJointId(link.joint.name)].idx_q for link in self.variant.links]
        return pin, model, model.createData(), index

    @property
    def passive(self) -> list[int]:
        return [i for i, link in enumerate(self.variant.links) if link.joint.passive]

    def positions(self, qs: np.ndarray) -> np.ndarray:
        """TCP position in the base frame for every row of ``qs``."""
        pin, model, data, index = self._model
        frame = model.getFrameId(self.link)
        offset = np.array(self.offset)
        out = np.zeros((len(qs), 3))
        for k, q in enumerate(qs):
            qq = np.zeros(model.nq)
            qq[index] = q
            pin.forwardKinematics(model, data, qq)
            pin.updateFramePlacements(model, data)
            out[k] = data.oMf[frame].act(offset)
        return out

    def path(self, qs: np.ndarray) -> np.ndarray:
        """``positions`` of every row of ``qs`` by the C forward kinematics of the loop driver
        (sim/block_loop.chain_points; equal to Pinocchio's to rounding, tests/test_tip_law.py):
        the TCP path of a run, tens of thousands of rows."""
        from vdc_compose.sim.block_loop import chain_points

        pin, model, data, index = self._model
        frame = model.frames[model.getFrameId(self.link)]
        try:
            chain = chain_data(model, index, frame.parentJoint, frame.placement.act(np.array(self.offset)))
        except NotImplementedError:  # a joint the C kinematics do not take: Pinocchio row by row
            return self.positions(qs)
        return chain_points(chain, qs)

    def hanging(self, q: np.ndarray) -> np.ndarray:
        """``q`` with the passive joints at their hanging rest (gravity torque zero on them),
        found by Newton on Pinocchio's gravity; the active joints keep their values."""
        pin, model, data, index = self._model
        passive = self.passive
        active = [i for i in range(len(self.variant.links)) if i not in passive]
        out = np.zeros(len(self.variant.links))
        out[active] = np.asarray(q, dtype=float)[active]
        for _ in range(30 if passive else 0):
            qq = np.zeros(model.nq)
            qq[index] = out
            g = pin.computeGeneralizedGravity(model, data, qq)[index][passive]
            if np.max(np.abs(g)) < 1e-10:
                break
            jac = pin.computeGeneralizedGravityDerivatives(model, data, qq)[np.ix_(index, index)]
            out[passive] -= np.linalg.solve(jac[np.ix_(passive, passive)], g)
        return out

    def solve(self, q_start: np.ndarray, target: Sequence[float], axes: Sequence[int], joints: Sequence[int],
              iterations: int = 40) -> np.ndarray:  # fmt: skip
        """Joint vector from ``q_start`` with ``joints`` moved so that the TCP coordinates
        ``axes`` reach ``target`` (passive joints hanging at rest); raises if Newton fails."""
        axes, joints, target = list(axes), list(joints), np.asarray(target, dtype=float)
        q = np.asarray(q_start, dtype=float).copy()
        for _ in range(iterations):
            residual = self.positions(self.hanging(q)[None, :])[0][axes] - target
            if np.max(np.abs(residual)) < 1e-10:
                break
            jac = np.zeros((len(axes), len(joints)))
            for k, i in enumerate(joints):
                step = q.copy()
                step[i] += 1e-7
                moved = self.positions(self.hanging(step)[None, :])[0][axes]
                jac[:, k] = (moved - residual - target) / 1e-7
            q[joints] -= np.linalg.solve(jac, residual)
        else:
            raise ValueError(f"inverse kinematics did not reach the TCP at {target.tolist()} within "
                             f"{iterations} Newton steps (out of reach?)")  # fmt: skip
        return self.hanging(q)
