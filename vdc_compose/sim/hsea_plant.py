"""Plant of the 1-DOF hydraulic series elastic actuator (P-V Fig. 1, P-VI Fig. 1), analytic.

Independent of the controller's derivation: two masses on a horizontal rail (load m_l,
piston m_p), the true piecewise-linear spring with its pretension zone between them (a
sharp kink, where the controller uses the smooth model of P-VI eq. 34), chamber pressure
dynamics with bulk modulus, dead volumes and leakage, square-root orifice flows and a
second-order spool with saturation (as sim/plant.py), smooth Coulomb + viscous friction of
piston and rail, stiff end stops, and a unilateral spring-damper contact at an obstacle.

State ``[x_l, v_l, x_c, v_c, p_a, p_b, spool, spool_rate]``: load position (joint
coordinate), piston position in its stroke, velocities, chamber pressures and the spool.
Spring compression ``x_sp = x_c - offset - x_l`` (positive: compressed). Integrated with
classical RK4 substeps inside each control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vdc_compose.kinds.series_elastic import SeriesElasticActuator
from vdc_compose.sim.plant import end_stop_force, valve_flows
from vdc_compose.variant.format import Variant


@dataclass(frozen=True)
class Contact:
    """Unilateral spring-damper environment at ``position`` (the load pushes into +x)."""

    position: float = math.inf  # m; inf = free space
    stiffness: float = 0.0  # N/m
    damping: float = 0.0  # N s/m

    def force(self, x: float, v: float) -> float:
        """Force of the environment on the load (>= 0, pushing back in -x)."""
        penetration = x - self.position
        if penetration <= 0:
            return 0.0
        return max(self.stiffness * penetration + self.damping * v, 0.0)


STIFF = Contact(0.30, 2.0e7, 2.0e4)  # steel stop on a frame: 20 000 N/mm
SOFT = Contact(0.30, 2.0e5, 2.0e3)  # rubber pad: 200 N/mm


@dataclass(frozen=True)
class HseaPlantOptions:
    contact: Contact = Contact()
    rail_coulomb: float = 20.0  # N, rail friction of the load (plant only)
    rail_viscous: float = 50.0  # N s/m
    friction_smoothing: float = 0.002  # m/s
    end_stop_stiffness: float = 2.0e8  # N/m
    end_stop_damping: float = 2.0e5  # N s/m
    substeps: int = 10  # RK4 steps per control period (0.1 ms; see tests/test_hsea.py)
    valve_open: bool = True  # False: spool held closed (free-oscillation tests)


@dataclass
class HseaPlant:
    variant: Variant
    options: HseaPlantOptions = field(default_factory=HseaPlantOptions)

    def __post_init__(self):
        self.actuator: SeriesElasticActuator = next(
            a for a in self.variant.actuators if a.kind == "series_elastic_cylinder")  # fmt: skip
        link = next(link for link in self.variant.links if link.joint.name == self.actuator.joint)
        a, c, v = self.actuator, self.actuator.cylinder, self.actuator.valve
        self.load_mass, self.piston_mass = link.inertial.mass, a.piston_mass
        self.area_a, self.area_b, self.stroke = c.area_a, c.area_b, c.stroke
        self.coulomb = 0.5 * (c.friction.coulomb_positive + c.friction.coulomb_negative)
        self.viscous = 0.5 * (c.friction.viscous_positive + c.friction.viscous_negative)
        self.valve_coefficient = v.coefficient
        self.spool_omega, self.spool_zeta = 2 * math.pi * v.natural_frequency, v.damping
        self.supply = self.variant.hydraulics.supply_pressure
        self.tank = self.variant.hydraulics.tank_pressure
        s = a.spring
        self.k1, self.k2, self.pretension = s.k_inner, s.k_outer, s.pretension
        self.joint_names = [a.joint]
        self.actuators = [a]
        self.n = 1

    # -- model pieces -------------------------------------------------------------------
    def spring_force(self, x_sp: float) -> float:
        """The true spring: slope k1 inside the pretension zone, k2 beyond (P-VI Fig. 3)."""
        magnitude = abs(x_sp)
        if magnitude <= self.pretension:
            return self.k1 * x_sp
        return math.copysign(self.k1 * self.pretension + self.k2 * (magnitude - self.pretension), x_sp)

    def compression(self, state: np.ndarray) -> float:
        return state[2] - self.actuator.offset - state[0]

    def _friction(self, coulomb: float, viscous: float, v: float) -> float:
        return coulomb * math.tanh(v / self.options.friction_smoothing) + viscous * v

    def chamber_volumes(self, x_c: float) -> tuple[float, float]:
        c = self.actuator.cylinder
        x = min(max(x_c, 0.0), self.stroke)
        return c.dead_volume_a + self.area_a * x, c.dead_volume_b + self.area_b * (self.stroke - x)

    # -- state ----------------------------------------------------------------------------
    def initial_state(self, x_l: float, p_b: float | None = None) -> np.ndarray:
        """At rest at load position ``x_l``, spring relaxed, piston force balanced."""
        p_b = self.supply / 3 if p_b is None else p_b
        p_a = p_b * self.area_b / self.area_a
        return np.array([x_l, 0.0, self.actuator.offset + x_l, 0.0, p_a, p_b, 0.0, 0.0])

    def derivatives(self, state: np.ndarray, command: float) -> np.ndarray:
        x_l, v_l, x_c, v_c, p_a, p_b, spool, spool_rate = state
        o = self.options
        f_s = self.spring_force(x_c - self.actuator.offset - x_l)
        f_env = o.contact.force(x_l, v_l)
        a_l = (f_s - f_env - self._friction(o.rail_coulomb, o.rail_viscous, v_l)) / self.load_mass
        target = command if o.valve_open else 0.0
        q_a, q_b, spool_rate, spool_acc = valve_flows(
            target, spool, spool_rate, self.spool_omega, self.spool_zeta, self.valve_coefficient,
            p_a, p_b, self.supply, self.tank)  # fmt: skip
        leak = self.actuator.cylinder.leakage * (p_a - p_b)
        volume_a, volume_b = self.chamber_volumes(x_c)
        beta = self.actuator.cylinder.bulk_modulus
        dp_a = beta / volume_a * (q_a - self.area_a * v_c - leak)
        dp_b = beta / volume_b * (q_b + self.area_b * v_c + leak)
        stop = end_stop_force(x_c, v_c, self.stroke, o)
        piston = self.area_a * p_a - self.area_b * p_b - self._friction(self.coulomb, self.viscous, v_c)
        a_c = (piston + stop - f_s) / self.piston_mass
        return np.array([v_l, a_l, v_c, a_c, dp_a, dp_b, spool_rate, spool_acc])

    def step(self, state: np.ndarray, command: float, period: float) -> np.ndarray:
        """Advance one control period with ``substeps`` RK4 steps (command held)."""
        h = period / self.options.substeps
        for _ in range(self.options.substeps):
            k1 = self.derivatives(state, command)
            k2 = self.derivatives(state + 0.5 * h * k1, command)
            k3 = self.derivatives(state + 0.5 * h * k2, command)
            k4 = self.derivatives(state + h * k3, command)
            state = state + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
            state[4:6] = np.clip(state[4:6], 1.0e4, 1.2 * self.supply)
        return state

    # -- analytic checks --------------------------------------------------------------------
    def hydraulic_stiffness(self, x_c: float) -> float:
        """``beta (A_a^2 / V_a + A_b^2 / V_b)`` of the blocked chambers at piston position x_c."""
        volume_a, volume_b = self.chamber_volumes(x_c)
        beta = self.actuator.cylinder.bulk_modulus
        return beta * (self.area_a**2 / volume_a + self.area_b**2 / volume_b)


def two_mass_frequencies_hz(load_mass: float, piston_mass: float, spring: float, hydraulic: float) -> np.ndarray:
    """Undamped modes of load -- spring -- piston -- oil column -- ground (rad/s -> Hz)."""
    mass = np.diag([load_mass, piston_mass])
    stiffness = np.array([[spring, -spring], [-spring, spring + hydraulic]])
    eigenvalues = np.linalg.eigvals(np.linalg.solve(mass, stiffness))
    return np.sort(np.sqrt(np.real(eigenvalues))) / (2 * math.pi)


def pv_natural_frequency_hz(spring: float, area: float, stroke: float, bulk_modulus: float, load_mass: float) -> float:
    """P-V eqs. 14-16: ``1/K_sys = 1/K_s + 1/K_hyd``, ``K_hyd = 4 B A^2 / V_t``, ``w = sqrt(K_sys/m_l)``."""
    hydraulic = 4 * bulk_modulus * area**2 / (area * stroke)  # V_t = A l_cyl (symmetric cylinder)
    system = 1.0 / (1.0 / spring + 1.0 / hydraulic)
    return math.sqrt(system / load_mass) / (2 * math.pi)
