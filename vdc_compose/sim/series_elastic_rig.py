"""The HSEA plant (sim/hsea_plant.py, state ``[x_l, v_l, x_c, v_c, p_a, p_b, spool, spool_rate]``)
behind the interface of the one closed loop (sim/closed_loop.run): what its sensors see (the
load encoder and the spring compression sensor, P-V Fig. 1), one valve command, and the
probes of the contact experiments (the true force on the wall, the compression)."""

from __future__ import annotations

import numpy as np


class SeriesElasticRig:
    """A 1-DOF series elastic actuator plant as the loop steps it."""

    def __init__(self, plant):
        self.plant = plant
        self.variant, self.actuators, self.joint_names = plant.variant, plant.actuators, plant.joint_names
        self.n = 1
        self.supply, self.tank = plant.supply, plant.tank
        actuator = plant.actuators[0]
        self.joint = actuator.joint
        # load position, then spring compression: both linear encoders (Heidenhain, MTS)
        self.sensor_types = ["prismatic", "prismatic"]
        self.extra_sensors = (f"x_sp.{actuator.name}",)

    def initial_state(self, q0) -> np.ndarray:
        return self.plant.initial_state(float(np.asarray(q0, dtype=float)[0]))

    def sensed(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``[x_l, x_sp]``, their rates, and the chamber pressures."""
        positions = np.array([state[0], self.plant.compression(state)])
        return positions, np.array([state[1], state[3] - state[1]]), state[4:6]

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        return self.plant.step(state, float(np.asarray(command).reshape(-1)[0]), period)

    def wall_force(self, state: np.ndarray) -> float:
        """Force of the wall on the load [N] (0 in free space)."""
        return self.plant.options.contact.force(state[0], state[1])

    def compression(self, state: np.ndarray) -> float:
        return self.plant.compression(state)
