"""The geared plant with a true backlash gap, compiled: ``GearBacklashPlant`` stepped in C.

Same equations as sim/gear_backlash.py: the drive side of every gear with a gap is a body of its own
(``theta_m``, ``dtheta_m`` at the joint), driven by its cylinder, coupled to the joint by
the dead-zone mesh torque (zero in the gap, a spring-damper on the penetration that can
push but never pull), written with ``if_else``, and the joint's bearing friction (Coulomb +
Stribeck + viscous, its five values run-time parameters).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from vdc_compose.sim.compiled_plant import CompiledArmPlant, Tape
from vdc_compose.sim.gear_backlash import GearBacklashPlant

BEARING = ("bearing_coulomb", "bearing_stribeck_ratio", "bearing_stribeck_velocity", "bearing_viscous",
           "bearing_smoothing")  # fmt: skip


@dataclass
class CompiledGearBacklashPlant(CompiledArmPlant, GearBacklashPlant):
    """``GearBacklashPlant`` (same state, ``rack_state``, ``deflections``) stepped in C; the
    gap, the mesh stiffness and damping and the drive inertia of every gear, and the bearing
    friction, are run-time parameters."""

    def state_size(self) -> int:
        return 2 * self.n + 4 * len(self.actuators) + 2 * len(self.racks)

    def state_layout(self) -> str:
        return f"{super().state_layout()[:-1]}, (theta_m, dtheta_m) x {len(self.racks)}]"

    def read_parameters(self, tape: Tape) -> dict:
        out = super().read_parameters(tape)
        out["mesh"] = {k: [tape(("gear", k, name), value) for name, value in zip(("gap", "stiffness", "damping"), gear)]
                       for k, gear in self.gears.items()}  # fmt: skip
        out["bearing"] = [tape(("options", name), getattr(self.options, name)) for name in BEARING]
        out["racks"] = {k: (i, tape(("rack", k, "inertia"), inertia)) for k, (i, inertia) in self.racks.items()}
        return out

    def topology(self) -> dict:
        return {**super().topology(), "racks": sorted((k, i) for k, (i, _) in self.racks.items())}

    def symbolic_mesh_torque(self, delta, rate, k: int):
        """``GearBacklashPlant.mesh_torque`` of gear ``k``: the dead zone of the tooth mesh."""
        gap, stiffness, damping = self._sym["mesh"][k]
        half = 0.5 * gap
        push = ca.fmax(stiffness * (delta - half) + damping * rate, 0.0)
        pull = ca.fmin(stiffness * (delta + half) + damping * rate, 0.0)
        return ca.if_else(delta > half, push, ca.if_else(delta < -half, pull, 0.0))

    def symbolic_bearing_friction(self, velocity):
        """``GearBacklashPlant.bearing_friction``: Coulomb + Stribeck + viscous, tanh sign."""
        coulomb, ratio, stribeck_velocity, viscous, smoothing = self._sym["bearing"]
        level = coulomb * (1.0 + (ratio - 1.0) * ca.exp(-((velocity / stribeck_velocity) ** 2)))
        return level * ca.tanh(velocity / smoothing) + viscous * velocity

    def symbolic_derivatives(self, state: ca.SX, command: ca.SX, time: ca.SX) -> ca.SX:
        n = self.n
        q, dq = state[:n], state[n : 2 * n]
        tau = [ca.SX(0)] * n
        d_hyd, d_rack = [], []
        racks = self._sym["racks"]
        for k, a in enumerate(self._sym["actuators"]):
            j = a.joint_index
            if k in racks:
                i, inertia = racks[k]
                theta, omega = state[i], state[i + 1]
                x, jac = a.position(theta)
                force, rates = self.symbolic_cylinder(k, state, command[k], x, jac * omega)
                torque = self.symbolic_mesh_torque(theta - q[j], omega - dq[j], k)
                tau[j] = tau[j] + torque - self.symbolic_bearing_friction(dq[j])
                d_rack += [omega, (jac * force - torque) / inertia]
            else:
                x, jac = a.position(q[j])
                force, rates = self.symbolic_cylinder(k, state, command[k], x, jac * dq[j])
                tau[j] = tau[j] + jac * force
            d_hyd += rates
        # (GearBacklashPlant has no passive-joint friction term; neither has this)
        return ca.vertcat(dq, self.symbolic_forward_dynamics(q, dq, tau, time), *d_hyd, *d_rack)

    def block_stepper(self):
        """The C loop driver steps this plant unless it records its deflections in ``step``."""
        return None if self.deflections is not None else super().block_stepper()

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        state = CompiledArmPlant.step(self, state, command, period)
        if self.deflections is not None:
            joints = [(i, self.actuators[k].joint_index) for k, (i, _) in self.racks.items()]
            self.deflections.append([state[i] - state[j] for i, j in joints])
        return state
