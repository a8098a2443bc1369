"""The plant: rigid-body dynamics from Pinocchio, hydraulics and valves of our own.

Independent of the controller's derivation: the arm's forward dynamics is Pinocchio's
ABA on the URDF export; each actuator is a valve-controlled cylinder with chamber
pressure dynamics (bulk modulus, dead volumes, leakage), square-root orifice flows,
second-order spool dynamics with saturation, Stribeck + Coulomb + viscous friction and
stiff end stops, mapped to the joint through its transmission. Integrated with
fixed-step classical Runge-Kutta (RK4) substeps inside each 1 ms control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vdc_compose.kinds.protocol import PYTHON_MATH
from vdc_compose.kinds.registry import kind_of
from vdc_compose.urdf import to_urdf
from vdc_compose.variant.format import Variant


@dataclass(frozen=True)
class PlantOptions:
    """Plant-only properties the variant does not describe (and mismatch factors)."""

    stribeck_ratio: float = 1.3  # static / Coulomb friction
    stribeck_velocity: float = 0.01  # m/s
    friction_smoothing: float = 0.002  # m/s, tanh zero-speed band of the plant model
    end_stop_stiffness: float = 2.0e8  # N/m
    end_stop_damping: float = 2.0e5  # N s/m
    substeps: int = 10  # RK4 steps per control period (0.1 ms; see tests/test_sim.py convergence)
    mass_scale: float = 1.0  # payload / inertia mismatch of the plant against the model
    friction_scale: float = 1.0
    valve_scale: float = 1.0
    bulk_modulus_scale: float = 1.0
    # True gear backlash of geared actuators (GearBacklashPlant, sim/gear_backlash.py only).
    backlash_true: float = 0.0027  # rad at the joint, whole gap (P-II Fig. 5: c_r - c_l = 0.0013 + 0.0014)
    backlash_stiffness: float = 1.5e6  # N m/rad at the joint, tooth mesh (1.85e8 N/m at a 0.09 m/rad rack)
    backlash_damping: float = 170.0  # N m s/rad at the joint (damping ratio 0.2 of the rack on the mesh)
    # A gap on named joints instead (GearBacklashPlant): (joint, gap, stiffness, damping, drive
    # inertia at the joint, 0 for the rack's own rack_mass u_p^2); empty: every rack and pinion.
    backlash_joints: tuple[tuple[str, float, float, float, float], ...] = ()
    # Bearing friction of every joint a geared actuator drives (GearBacklashPlant only), load side.
    bearing_coulomb: float = 0.0  # N m, T_c
    bearing_stribeck_ratio: float = 1.3  # T_s / T_c
    bearing_stribeck_velocity: float = 0.01  # rad/s, v_s
    bearing_viscous: float = 0.0  # N m s/rad
    bearing_smoothing: float = 2.0e-5  # rad/s, tanh zero-speed band v_e


@dataclass(frozen=True)
class PayloadMount:
    """Where a payload rides: the point ``offset`` [m] in the frame of a link or of the tool (the TCP)."""

    frame: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class ActuatorPlant:
    name: str
    joint_index: int
    area_a: float
    area_b: float
    flow_area_a: float
    flow_area_b: float
    stroke: float
    dead_volume_a: float
    dead_volume_b: float
    bulk_modulus: float
    leakage: float
    valve_coefficient: float
    spool_omega: float
    spool_zeta: float
    coulomb: float
    viscous: float
    position: callable  # q -> (x, dx/dq)


def _transmission(actuator):
    """The plant part of ``actuator``'s kind (hydraulics and ``q -> (x, dx/dq)``), in floats."""
    plant = _plant_part(actuator)
    if plant is None:
        raise TypeError(f"no plant model for actuator kind {actuator.kind}")
    return plant(actuator, PYTHON_MATH)


def _plant_part(actuator):
    """The plant part of the actuator's registered kind; None for an unregistered one."""
    try:
        return kind_of(actuator).plant
    except LookupError:
        return None


@dataclass
class ArmPlant:
    """State ``[q, dq, (p_a, p_b, spool, spool_rate) per actuator]``. With a ``payload_mount``
    the plant carries a point mass there whose mass ``set_payload`` changes between periods."""

    variant: Variant
    options: PlantOptions = field(default_factory=PlantOptions)
    payload_mount: PayloadMount | None = None

    def __post_init__(self):
        import pinocchio as pin

        self._pin = pin
        self.model = pin.buildModelFromXML(to_urdf(self.variant))
        for inertia in self.model.inertias:
            inertia.mass = inertia.mass * self.options.mass_scale
            inertia.inertia = inertia.inertia * self.options.mass_scale
        self.model.gravity.linear = np.array(self.variant.base.gravity, dtype=float)
        self.data = self.model.createData()
        self._mount_payload()
        names = [link.joint.name for link in self.variant.links]
        self.joint_names = names
        self._index = [self.model.joints[self.model.getJointId(n)].idx_q for n in names]
        o = self.options
        self.actuators = []
        for a in self.variant.actuators:
            c, v = _transmission(a), a.valve
            self.actuators.append(ActuatorPlant(
                a.name, names.index(a.joint), c.area_a, c.area_b, c.flow_area_a, c.flow_area_b, c.stroke,
                c.dead_volume_a, c.dead_volume_b, c.bulk_modulus * o.bulk_modulus_scale, c.leakage,
                v.coefficient * o.valve_scale, 2 * math.pi * v.natural_frequency, v.damping,
                c.coulomb * o.friction_scale, c.viscous * o.friction_scale, c.position))  # fmt: skip
        self._passive_friction = [(j, link.joint.friction) for j, link in enumerate(self.variant.links)
                                  if link.joint.passive and link.joint.friction > 0]  # fmt: skip
        self.time = 0.0  # s; read by plants with prescribed motion
        self.supply = self.variant.hydraulics.supply_pressure
        self.tank = self.variant.hydraulics.tank_pressure
        self.n = len(names)

    # -- payload --------------------------------------------------------------------
    def _mount_payload(self) -> None:
        """The joint that carries the payload mount and the mount's placement in that joint's frame."""
        self.payload_mass = 0.0  # kg
        self.payload_point = np.zeros(3)  # m, in the frame of the carrying joint
        self._nominal_inertias = [self._pin.Inertia(inertia) for inertia in self.model.inertias]
        if self.payload_mount is None:
            return
        frame_id = self.model.getFrameId(self.payload_mount.frame)
        if frame_id >= self.model.nframes:
            raise ValueError(f"payload mount: '{self.payload_mount.frame}' is no link or tool of {self.variant.name}")
        frame = self.model.frames[frame_id]
        self.payload_joint = int(frame.parentJoint)  # Pinocchio joint id of the fixed-base model
        self._mount_placement = self._pin.SE3(frame.placement)
        self.payload_point = self._mount_placement.act(np.asarray(self.payload_mount.offset, dtype=float))

    def set_payload(self, mass_kg: float, offset_m=(0.0, 0.0, 0.0)) -> None:
        """From now on the payload is a point mass ``mass_kg`` at the mount point + ``offset_m``
        (in the mount frame); 0 drops it. Called between control periods."""
        if self.payload_mount is None:
            raise ValueError(f"plant of {self.variant.name} was built without a payload_mount")
        mass_kg = float(mass_kg)
        if not (math.isfinite(mass_kg) and mass_kg >= 0):
            raise ValueError(f"payload mass must be finite and >= 0, not {mass_kg}")
        point = np.add(self.payload_mount.offset, np.asarray(offset_m, dtype=float))
        self.payload_mass, self.payload_point = mass_kg, self._mount_placement.act(point)
        for model, joint in self._payload_models():
            self._carry(model, joint)

    def _payload_models(self) -> list[tuple[object, int]]:
        """The Pinocchio models the plant integrates and the payload's joint id in each."""
        return [(self.model, self.payload_joint)]

    def _carry(self, model, joint: int) -> None:
        nominal = self._nominal_inertias[self.payload_joint]  # same body in every model
        if self.payload_mass == 0.0:
            model.inertias[joint] = self._pin.Inertia(nominal)
        else:
            point_mass = self._pin.Inertia(self.payload_mass, self.payload_point, np.zeros((3, 3)))
            model.inertias[joint] = nominal + point_mass

    # -- state ----------------------------------------------------------------------
    def initial_state(self, q0) -> np.ndarray:
        """At rest at ``q0`` with chamber pressures that hold the arm against gravity."""
        q0 = np.asarray(q0, dtype=float)
        gravity = self._gravity_torque(q0)
        state = [*q0, *np.zeros(self.n)]
        for a in self.actuators:
            _, jac = a.position(q0[a.joint_index])
            force = gravity[a.joint_index] / jac
            # p_a A_a - p_b A_b = force with p_b at a third of the supply
            p_b = self.supply / 3
            p_a = min(max((force + p_b * a.area_b) / a.area_a, self.tank + 1e5), self.supply - 1e5)
            state += [p_a, p_b, 0.0, 0.0]
        return np.array(state)

    def _gravity_torque(self, q):
        qq = np.zeros(self.model.nq)
        qq[self._index] = q
        return self._pin.computeGeneralizedGravity(self.model, self.data, qq)[self._index]

    # -- dynamics -------------------------------------------------------------------
    def piston_state(self, state):
        q, dq = state[: self.n], state[self.n : 2 * self.n]
        out = []
        for a in self.actuators:
            x, jac = a.position(q[a.joint_index])
            out.append((x, jac * dq[a.joint_index], jac))
        return out

    def derivatives(self, state: np.ndarray, command: np.ndarray) -> np.ndarray:
        n = self.n
        q, dq = state[:n], state[n : 2 * n]
        tau = np.zeros(n)
        d_hyd = []
        for k, a in enumerate(self.actuators):
            x, jac = a.position(q[a.joint_index])
            v = jac * dq[a.joint_index]
            force, rates = self.cylinder(k, state, command[k], x, v)
            tau[a.joint_index] += jac * force
            d_hyd += rates
        for j, damping in self._passive_friction:
            tau[j] -= damping * dq[j]  # passive joints: viscous pin friction
        ddq = self.joint_acceleration(q, dq, tau)
        return np.concatenate([dq, ddq, d_hyd])

    def cylinder(self, k: int, state: np.ndarray, command: float, x: float, v: float):
        """Piston force and ``[dp_a, dp_b, spool rate, spool acceleration]`` of actuator
        ``k`` at piston position ``x`` and velocity ``v``."""
        a, o = self.actuators[k], self.options
        p_a, p_b, spool, spool_rate = state[2 * self.n + 4 * k : 2 * self.n + 4 * k + 4].tolist()  # floats: faster
        q_a, q_b, spool_rate, spool_acc = valve_flows(
            command, spool, spool_rate, a.spool_omega, a.spool_zeta, a.valve_coefficient,
            p_a, p_b, self.supply, self.tank)  # fmt: skip
        leak = a.leakage * (p_a - p_b)
        volume_a = a.dead_volume_a + a.flow_area_a * min(max(x, 0.0), a.stroke)
        volume_b = a.dead_volume_b + a.flow_area_b * (a.stroke - min(max(x, 0.0), a.stroke))
        dp_a = a.bulk_modulus / volume_a * (q_a - a.flow_area_a * v - leak)
        dp_b = a.bulk_modulus / volume_b * (q_b + a.flow_area_b * v + leak)
        friction = self._friction(a, v)
        force = a.area_a * p_a - a.area_b * p_b - friction + end_stop_force(x, v, a.stroke, o)
        return force, [dp_a, dp_b, spool_rate, spool_acc]

    def joint_acceleration(self, q, dq, tau) -> np.ndarray:
        """Forward dynamics of the arm (Pinocchio ABA, fixed base)."""
        qq, vv, tt = (np.zeros(self.model.nv) for _ in range(3))
        qq[self._index], vv[self._index], tt[self._index] = q, dq, tau
        return self._pin.aba(self.model, self.data, qq, vv, tt)[self._index]

    def _friction(self, a: ActuatorPlant, v: float) -> float:
        o = self.options
        stribeck = a.coulomb * (1 + (o.stribeck_ratio - 1) * math.exp(-((v / o.stribeck_velocity) ** 2)))
        return stribeck * math.tanh(v / o.friction_smoothing) + a.viscous * v

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        """Advance one control period with ``substeps`` RK4 steps (command held)."""
        h = period / self.options.substeps
        start = self.time
        for i in range(self.options.substeps):
            t = start + i * h
            self.time = t  # stage times, for plants with prescribed motion
            k1 = self.derivatives(state, command)
            self.time = t + 0.5 * h
            k2 = self.derivatives(state + 0.5 * h * k1, command)
            k3 = self.derivatives(state + 0.5 * h * k2, command)
            self.time = t + h
            k4 = self.derivatives(state + h * k3, command)
            state = state + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
            self._clamp_pressures(state)
        self.time = start + period
        return state

    def _clamp_pressures(self, state):
        n = self.n
        for k in range(len(self.actuators)):
            for j in (0, 1):
                i = 2 * n + 4 * k + j
                state[i] = min(max(state[i], 1.0e4), 1.2 * self.supply)


def valve_flows(command: float, spool: float, spool_rate: float, omega: float, zeta: float, coefficient: float,
                p_a: float, p_b: float, supply: float, tank: float) -> tuple[float, float, float, float]:
    """Second-order spool with saturation and square-root orifices (VDC_NOTES sec. 5):
    ``(q_a, q_b, spool rate, spool acceleration)``; the rate is zeroed at a saturated stop."""
    spool_acc = omega**2 * (command - spool) - 2 * zeta * omega * spool_rate
    if (spool >= 1 and spool_acc > 0) or (spool <= -1 and spool_acc < 0):
        spool_acc, spool_rate = 0.0, 0.0
    u = min(max(spool, -1.0), 1.0)
    if u >= 0:
        q_a = coefficient * u * _root(supply - p_a)
        q_b = -coefficient * u * _root(p_b - tank)
    else:
        q_a = coefficient * u * _root(p_a - tank)
        q_b = -coefficient * u * _root(supply - p_b)
    return q_a, q_b, spool_rate, spool_acc


def end_stop_force(x: float, v: float, stroke: float, options) -> float:
    """Spring-damper force of the piston's end stops at position ``x`` in ``[0, stroke]``."""
    if x < 0:
        return options.end_stop_stiffness * (-x) - options.end_stop_damping * min(v, 0.0)
    if x > stroke:
        return -options.end_stop_stiffness * (x - stroke) - options.end_stop_damping * max(v, 0.0)
    return 0.0


def _root(dp: float) -> float:
    return math.copysign(math.sqrt(abs(dp)), dp)
