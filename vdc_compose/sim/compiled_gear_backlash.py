"""The geared plant with a true backlash gap, compiled: ``GearBacklashPlant`` stepped in C.

Same equations as sim/gear_backlash.py: every rack-and-pinion rack is a body of its own
(``theta_m``, ``dtheta_m`` at the joint), driven by its cylinder, coupled to the joint by
the dead-zone mesh torque (zero in the gap, a spring-damper on the penetration that can
push but never pull), written with ``if_else``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from vdc_compose.sim.compiled_plant import CompiledArmPlant
from vdc_compose.sim.forward_dynamics import TreeDynamics
from vdc_compose.sim.gear_backlash import GearBacklashPlant


@dataclass
class CompiledGearBacklashPlant(CompiledArmPlant, GearBacklashPlant):
    """``GearBacklashPlant`` (same state, ``rack_state``, ``deflections``) stepped in C."""

    def state_size(self) -> int:
        return 2 * self.n + 4 * len(self.actuators) + 2 * len(self.racks)

    def state_layout(self) -> str:
        return f"{super().state_layout()[:-1]}, (theta_m, dtheta_m) x {len(self.racks)}]"

    def symbolic_mesh_torque(self, delta, rate):
        """``GearBacklashPlant.mesh_torque``: the dead zone of the tooth mesh."""
        o = self.options
        half = 0.5 * o.backlash_true
        push = ca.fmax(o.backlash_stiffness * (delta - half) + o.backlash_damping * rate, 0.0)
        pull = ca.fmin(o.backlash_stiffness * (delta + half) + o.backlash_damping * rate, 0.0)
        return ca.if_else(delta > half, push, ca.if_else(delta < -half, pull, 0.0))

    def symbolic_derivatives(self, state: ca.SX, command: ca.SX, time: ca.SX) -> ca.SX:
        n = self.n
        q, dq = state[:n], state[n : 2 * n]
        tau = [ca.SX(0)] * n
        d_hyd, d_rack = [], []
        for k, a in enumerate(self.actuators):
            j = a.joint_index
            if k in self.racks:
                i, inertia = self.racks[k]
                theta, omega = state[i], state[i + 1]
                x, jac = self._transmissions[k](theta)
                force, rates = self.symbolic_cylinder(k, state, command[k], x, jac * omega)
                torque = self.symbolic_mesh_torque(theta - q[j], omega - dq[j])
                tau[j] = tau[j] + torque
                d_rack += [omega, (jac * force - torque) / inertia]
            else:
                x, jac = self._transmissions[k](q[j])
                force, rates = self.symbolic_cylinder(k, state, command[k], x, jac * dq[j])
                tau[j] = tau[j] + jac * force
            d_hyd += rates
        # (GearBacklashPlant has no passive-joint friction term; neither has this)
        order = self._index
        q_p, dq_p, tau_p = ([None] * n for _ in range(3))
        for j, i in enumerate(order):
            q_p[i], dq_p[i], tau_p[i] = q[j], dq[j], tau[j]
        ddq_p = TreeDynamics(self.model).forward_dynamics(ca.vertcat(*q_p), ca.vertcat(*dq_p), ca.vertcat(*tau_p))
        ddq = ca.vertcat(*[ddq_p[i] for i in order])
        return ca.vertcat(dq, ddq, *d_hyd, *d_rack)

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        state = CompiledArmPlant.step(self, state, command, period)
        if self.deflections is not None:
            joints = [(i, self.actuators[k].joint_index) for k, (i, _) in self.racks.items()]
            self.deflections.append([state[i] - state[j] for i, j in joints])
        return state
