"""True gear backlash: the drive side of a gear is a body of its own, coupled to the joint through a gap.

For every rack-and-pinion actuator (or, with ``PlantOptions.backlash_joints``, the geared
actuator of every joint named there: any kind with a ``gear_ratio``, e.g. rack and pinion,
helical rotary, hydraulic motor) the drive side (rack + piston, helical piston, motor) gets
its own state, written as the joint angle it would impose, ``theta_m`` (for a rack
``(x - stroke / 2) / u_p``, rad at the joint), with inertia ``rack_mass u_p^2`` or the
drive inertia given. The tooth mesh transmits a torque only when
the deflection ``delta = theta_m - q`` is outside the gap ``[-b/2, b/2]`` (a dead zone
of width ``b``, ``backlash_true`` or the joint's gap), as a stiff spring-damper on the penetration that can push
but never pull. Inside the gap the joint and the rack move independently: the joint
coasts, the rack is driven by its chamber pressures against its own friction. This is
the plant's backlash, not the controller's smooth model (P-II eq. 49 is its ideal
limit). The joint's bearing (the slew bearing) has Coulomb + Stribeck + viscous friction,
``T_f(v) = (T_c + (T_s - T_c) exp(-(v / v_s)^2)) tanh(v / v_e) + b v`` (the Stribeck curve
of Armstrong-Helouvry, Dupont and Canudas de Wit, Automatica 30(7), 1994, eq. 3 with the
Gaussian decay; the sign regularised by a tanh of band ``v_e``, as the plant's piston
friction), on the load side of the gap. Integrated by the same RK4 substeps as ``ArmPlant``; the substep count that
converges is set in the scenarios (tests/test_backlash_sim.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vdc_compose.kinds.rack_and_pinion import RackAndPinionActuator
from vdc_compose.sim.plant import ArmPlant

BACKLASH_SUBSTEPS = 20  # RK4 substeps for the geared plant (0.05 ms; tests/test_backlash_sim.py)


@dataclass
class GearBacklashPlant(ArmPlant):
    """State ``[q, dq, (p_a, p_b, spool, spool_rate) per actuator, (theta_m, dtheta_m) per
    gear with a gap]``; the joint encoder still measures ``q`` (load side)."""

    deflections: list | None = field(default=None)  # when a list: theta_m - q per rack, every period

    def __post_init__(self):
        super().__post_init__()
        self.racks: dict[int, tuple[int, float]] = {}  # actuator -> (state index, inertia at the joint)
        self.gears: dict[int, tuple[float, float, float]] = {}  # actuator -> (gap, stiffness, damping)
        slot = 2 * self.n + 4 * len(self.actuators)
        for k, (_, gear) in gear_specs(self.variant, self.options).items():
            self.racks[k], self.gears[k] = (slot, gear[3]), gear[:3]
            slot += 2

    def initial_state(self, q0) -> np.ndarray:
        """At rest, every rack centred in its gap."""
        state = super().initial_state(q0)
        extra = []
        for k in self.racks:
            extra += [float(np.asarray(q0, dtype=float)[self.actuators[k].joint_index]), 0.0]
        return np.concatenate([state, extra])

    def rack_state(self, state: np.ndarray, k: int) -> tuple[float, float]:
        """``(theta_m, dtheta_m)`` of rack-and-pinion actuator ``k`` (rad, rad/s at the joint)."""
        i, _ = self.racks[k]
        return float(state[i]), float(state[i + 1])

    def mesh_torque(self, delta: float, rate: float, k: int | None = None) -> float:
        """Torque on the joint from gear ``k``'s drive side (default: the options' gap) at
        deflection ``delta`` and its rate: zero in the gap, a spring-damper on the
        penetration outside it, never pulling."""
        o = self.options
        gap, stiffness, damping = (o.backlash_true, o.backlash_stiffness, o.backlash_damping) if k is None \
            else self.gears[k]  # fmt: skip
        half = 0.5 * gap
        if delta > half:
            return max(stiffness * (delta - half) + damping * rate, 0.0)
        if delta < -half:
            return min(stiffness * (delta + half) + damping * rate, 0.0)
        return 0.0

    def bearing_friction(self, velocity: float) -> float:
        """Friction torque of a geared joint's bearing at joint speed ``velocity`` (opposes it)."""
        o = self.options
        if o.bearing_coulomb == 0.0 and o.bearing_viscous == 0.0:
            return 0.0
        decay = math.exp(-((velocity / o.bearing_stribeck_velocity) ** 2))
        level = o.bearing_coulomb * (1.0 + (o.bearing_stribeck_ratio - 1.0) * decay)
        return level * math.tanh(velocity / o.bearing_smoothing) + o.bearing_viscous * velocity

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        state = super().step(state, command, period)
        if self.deflections is not None:
            joints = [(i, self.actuators[k].joint_index) for k, (i, _) in self.racks.items()]
            self.deflections.append([state[i] - state[j] for i, j in joints])
        return state

    def piston_state(self, state):
        out = super().piston_state(state)
        for k in self.racks:
            theta, omega = self.rack_state(state, k)
            x, jac = self.actuators[k].position(theta)
            out[k] = (x, jac * omega, jac)
        return out

    def derivatives(self, state: np.ndarray, command: np.ndarray) -> np.ndarray:
        n = self.n
        q, dq = state[:n].tolist(), state[n : 2 * n].tolist()
        tau = np.zeros(n)
        d_hyd, d_rack = [], []
        for k, a in enumerate(self.actuators):
            j = a.joint_index
            if k in self.racks:
                i, inertia = self.racks[k]
                theta, omega = state[i].item(), state[i + 1].item()
                x, jac = a.position(theta)
                force, rates = self.cylinder(k, state, command[k].item(), x, jac * omega)
                torque = self.mesh_torque(theta - q[j], omega - dq[j], k)
                tau[j] += torque - self.bearing_friction(dq[j])
                d_rack += [omega, (jac * force - torque) / inertia]
            else:
                x, jac = a.position(q[j])
                force, rates = self.cylinder(k, state, command[k].item(), x, jac * dq[j])
                tau[j] += jac * force
            d_hyd += rates
        ddq = self.joint_acceleration(state[:n], state[n : 2 * n], tau)
        return np.concatenate([dq, ddq, d_hyd, d_rack])


def gear_specs(variant, options) -> dict[int, tuple[object, tuple[float, float, float, float]]]:
    """Actuator index -> (its entry, (gap, stiffness, damping, drive inertia at the joint)) of
    every gear with a gap: the joints of ``options.backlash_joints``, or when it is empty every
    rack and pinion with the options' gap. Raises ``ValueError`` naming a joint that has no
    geared actuator (no ``gear_ratio``) or no drive inertia."""
    named = {joint: values for joint, *values in options.backlash_joints}
    driven = {spec.joint: k for k, spec in enumerate(variant.actuators)}
    unknown = sorted(set(named) - set(driven))
    if unknown:
        raise ValueError(f"backlash on joint '{unknown[0]}': no actuator drives it (actuated joints: "
                         f"{', '.join(driven)})")  # fmt: skip
    out = {}
    for k, spec in enumerate(variant.actuators):
        if named:
            if spec.joint not in named:
                continue
            gap, stiffness, damping, inertia = named[spec.joint]
        elif isinstance(spec, RackAndPinionActuator):
            gap, stiffness, damping, inertia = (options.backlash_true, options.backlash_stiffness,
                                                options.backlash_damping, 0.0)  # fmt: skip
        else:
            continue
        ratio = getattr(spec, "gear_ratio", None)
        if ratio is None:
            raise ValueError(f"backlash on joint '{spec.joint}': its actuator '{spec.name}' (kind {spec.kind}) "
                             "has no gear")  # fmt: skip
        if inertia <= 0:
            inertia = getattr(spec, "rack_mass", 0.0) * ratio**2
        if inertia <= 0:
            raise ValueError(f"{spec.name}: a gear with backlash needs rack_mass > 0 or a drive_inertia "
                             f"(the inertia of its driving side at joint '{spec.joint}')")  # fmt: skip
        out[k] = (spec, (float(gap), float(stiffness), float(damping), float(inertia)))
    return out
