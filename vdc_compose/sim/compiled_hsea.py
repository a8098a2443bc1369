"""The series elastic actuator plant compiled: ``HseaPlant`` (sim/hsea_plant.py) stepped in C.

Same equations: the two masses on the rail, the true piecewise-linear spring with its
pretension kink, the unilateral contact, the chamber pressures, the square-root orifices
and the saturating spool, the end stops, RK4 substeps with the pressure clamp. Every
number (masses, spring rates, cylinder, valve, friction, supply and tank, the contact's
position, stiffness and damping) is a run-time parameter; the substeps and whether the
valve is held closed are the topology (sim/compiled_plant.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np

from vdc_compose.sim.compiled_plant import CompiledMixin, Tape, rk4_functions, symbolic_end_stop, symbolic_valve
from vdc_compose.sim.hsea_plant import HseaPlant

_FIELDS = ("load_mass", "piston_mass", "area_a", "area_b", "stroke", "coulomb", "viscous", "valve_coefficient",
           "spool_omega", "spool_zeta", "supply", "tank", "k1", "k2", "pretension")  # fmt: skip
_OPTIONS = ("rail_coulomb", "rail_viscous", "friction_smoothing", "end_stop_stiffness", "end_stop_damping")


@dataclass
class CompiledHseaPlant(CompiledMixin, HseaPlant):
    """``HseaPlant`` (same state ``[x_l, v_l, x_c, v_c, p_a, p_b, spool, spool_rate]``) in C."""

    timed = False

    def __post_init__(self):
        super().__post_init__()
        self._attach(1)

    def state_size(self) -> int:
        return 8

    def read_parameters(self, tape: Tape) -> dict:
        """Every number the symbolic model uses, through ``tape``."""
        c, o = self.actuator.cylinder, self.options
        values = {name: tape(("hsea", name), getattr(self, name)) for name in _FIELDS}
        values.update({name: tape(("options", name), getattr(o, name)) for name in _OPTIONS})
        if self.in_contact_space():  # free space (position inf): no contact term at all
            values.update({f"contact_{name}": tape(("contact", name), getattr(o.contact, name))
                           for name in ("position", "stiffness", "damping")})  # fmt: skip
        values.update({name: tape(("cylinder", name), getattr(c, name))
                       for name in ("leakage", "bulk_modulus", "dead_volume_a", "dead_volume_b")})  # fmt: skip
        values["offset"] = tape(("actuator", "offset"), self.actuator.offset)
        return {"hsea": SimpleNamespace(**values)}

    def in_contact_space(self) -> bool:
        """Whether there is an obstacle (a finite contact position)."""
        return math.isfinite(self.options.contact.position)

    def topology(self) -> dict:
        return {"plant": f"{type(self).__module__}.{type(self).__qualname__}", "substeps": self.options.substeps,
                "valve_open": self.options.valve_open, "contact": self.in_contact_space()}  # fmt: skip

    def symbolic_derivatives(self, state: ca.SX, command: ca.SX, time=None) -> ca.SX:
        """``HseaPlant.derivatives`` in CasADi."""
        s = self._sym["hsea"]
        x_l, v_l, x_c, v_c, p_a, p_b, spool, spool_rate = (state[i] for i in range(8))
        x_sp = x_c - s.offset - x_l
        magnitude = ca.fabs(x_sp)
        f_s = ca.if_else(magnitude <= s.pretension, s.k1 * x_sp,
                         ca.sign(x_sp) * (s.k1 * s.pretension + s.k2 * (magnitude - s.pretension)))  # fmt: skip
        f_env = ca.SX(0.0)
        if self.in_contact_space():
            penetration = x_l - s.contact_position
            f_env = ca.if_else(penetration <= 0, 0.0,
                               ca.fmax(s.contact_stiffness * penetration + s.contact_damping * v_l, 0.0))  # fmt: skip

        def friction(coulomb, viscous, v):
            return coulomb * ca.tanh(v / s.friction_smoothing) + viscous * v

        a_l = (f_s - f_env - friction(s.rail_coulomb, s.rail_viscous, v_l)) / s.load_mass
        target = command[0] if self.options.valve_open else 0.0
        q_a, q_b, spool_rate, spool_acc = symbolic_valve(target, spool, spool_rate, s.spool_omega, s.spool_zeta,
                                                         s.valve_coefficient, p_a, p_b, s.supply, s.tank)  # fmt: skip
        leak = s.leakage * (p_a - p_b)
        x = ca.fmin(ca.fmax(x_c, 0.0), s.stroke)
        volume_a, volume_b = s.dead_volume_a + s.area_a * x, s.dead_volume_b + s.area_b * (s.stroke - x)
        dp_a = s.bulk_modulus / volume_a * (q_a - s.area_a * v_c - leak)
        dp_b = s.bulk_modulus / volume_b * (q_b + s.area_b * v_c + leak)
        stop = symbolic_end_stop(x_c, v_c, s.stroke, s)
        piston = s.area_a * p_a - s.area_b * p_b - friction(s.coulomb, s.viscous, v_c)
        a_c = (piston + stop - f_s) / s.piston_mass
        return ca.vertcat(v_l, a_l, v_c, a_c, dp_a, dp_b, spool_rate, spool_acc)

    def clamped(self, state: ca.SX) -> ca.SX:
        """The pressure clamp after every substep (``HseaPlant.step``)."""
        out = [state[i] for i in range(8)]
        for i in (4, 5):
            out[i] = ca.fmin(ca.fmax(out[i], 1.0e4), 1.2 * self._sym["hsea"].supply)
        return ca.vertcat(*out)

    def plant_functions(self, p: ca.SX) -> list[ca.Function]:
        return rk4_functions(self, p, 1, timed=self.timed)

    def _checked(self, state) -> np.ndarray:
        state = np.ascontiguousarray(state, dtype=float)
        if state.shape != (8,):
            raise ValueError(f"compiled HSEA plant {self.variant.name}: state has shape {state.shape}, expected (8,) "
                             "= [x_l, v_l, x_c, v_c, p_a, p_b, spool, spool_rate]")  # fmt: skip
        return state

    def derivatives(self, state: np.ndarray, command: float) -> np.ndarray:
        return self._derivative_call(self._checked(state), (float(command),)).copy()

    def step(self, state: np.ndarray, command: float, period: float) -> np.ndarray:
        """Advance one control period with ``substeps`` RK4 steps (command held), in C."""
        return self._step_call(self._checked(state), (float(command),), (float(period),), (0.0,)).copy()
