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

    def sensed_channels(self):
        """``sensed`` as state differences, for the C loop driver (sim/block_loop.py)."""
        from vdc_compose.sim.block_loop import Channels

        offset = float(self.plant.actuator.offset)  # compression = (x_c - offset) - x_l
        return Channels(((0, -1, 0.0), (2, 0, offset)), ((1, -1, 0.0), (3, 1, 0.0)), ((4, -1, 0.0), (5, -1, 0.0)))

    def block_stepper(self):
        """The inner plant's period step (a compiled plant), or None."""
        own = getattr(self.plant, "block_stepper", None)
        return own() if own is not None else None

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        return self.plant.step(state, float(np.asarray(command).reshape(-1)[0]), period)

    def wall_force(self, state: np.ndarray) -> float:
        """Force of the wall on the load [N] (0 in free space)."""
        return self.plant.options.contact.force(state[0], state[1])

    def compression(self, state: np.ndarray) -> float:
        return self.plant.compression(state)
