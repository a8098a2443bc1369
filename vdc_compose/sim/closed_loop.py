"""The 1 kHz loop: plant -> sensors -> controller -> valve commands -> plant."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from vdc_compose.sim.plant import ArmPlant
from vdc_compose.sim.recording import recorded
from vdc_compose.sim.sensors import SensorModel, SensorOptions


@dataclass
class Trace:
    time: np.ndarray
    q: np.ndarray  # true joint positions (n_t x n)
    q_d: np.ndarray
    u: np.ndarray  # valve commands (n_t x n_actuators)
    pressures: np.ndarray  # true (n_t x 2 n_actuators)
    status: np.ndarray
    joint_names: list[str] = field(default_factory=list)
    actuator_names: list[str] = field(default_factory=list)
    linear_joints: tuple[str, ...] = ()  # prismatic joints: plotted in mm instead of degrees


@dataclass
class TickSignals:
    """Signals of the current tick beyond joints and pressures, set by ``run``'s ``on_tick``:
    further sensors (e.g. the platform's IMU) and, for Cartesian controllers, the references
    that replace the joint references."""

    sensors: dict[str, float] = field(default_factory=dict)
    references: dict[str, float] | None = None


class VdcLoopController:
    """The generated controller behind the loop's array interface."""

    def __init__(self, controller, joint_names, actuator_names, supply, tank, tick: TickSignals | None = None):
        self.controller = recorded(controller)  # itself, unless a test-bench recording is active
        self.joints, self.actuators = joint_names, actuator_names
        self.supply, self.tank = supply, tank
        self.tick = tick

    def __call__(self, q, dq, pressures, q_d, dq_d, ddq_d):
        sensors = {"p_s": self.supply, "p_t": self.tank}
        references = {}
        for j, name in enumerate(self.joints):
            sensors[f"q.{name}"], sensors[f"dq.{name}"] = q[j], dq[j]
            references.update({f"q_d.{name}": q_d[j], f"dq_d.{name}": dq_d[j], f"ddq_d.{name}": ddq_d[j]})
        for k, name in enumerate(self.actuators):
            sensors[f"p_a.{name}"], sensors[f"p_b.{name}"] = pressures[2 * k], pressures[2 * k + 1]
        if self.tick is not None:
            sensors.update(self.tick.sensors)
            if self.tick.references is not None:
                references = self.tick.references
        out = self.controller.step(sensors, references)
        self.last_outputs = out  # diagnostics (adapted parameters) of the latest step
        return np.array([out[f"u.{name}"] for name in self.actuators]), out["status"]


class ProportionalController:
    """Baseline: independent joint P control of the valves, ``u = sat(k_p (q_d - q))``."""

    def __init__(self, gains, joint_of_actuator):
        self.gains = np.asarray(gains, dtype=float)
        self.joint_of_actuator = joint_of_actuator

    def __call__(self, q, dq, pressures, q_d, dq_d, ddq_d):
        error = np.array([q_d[j] - q[j] for j in self.joint_of_actuator])
        return np.clip(self.gains * error, -1.0, 1.0), 0


def run(plant: ArmPlant, controller: Callable, reference: Callable, duration: float, q0,
        sensor_options: SensorOptions | None = None, seed: int = 0,
        progress: Callable[[float], None] | None = None,
        on_tick: Callable[[float, np.ndarray], None] | None = None) -> Trace:  # fmt: skip
    """Close the loop for ``duration`` s from ``q0``; ``on_tick(t, state)`` is called at the
    start of every period (before the sensors are read), e.g. to update ``TickSignals``."""
    sensor_options = sensor_options or SensorOptions()
    period = 1.0 / plant.variant.control.rate_hz
    steps = int(round(duration / period))
    state = plant.initial_state(q0)
    n, m = plant.n, len(plant.actuators)
    pressures0 = state[2 * n : 2 * n + 4 * m].reshape(m, 4)[:, :2].ravel()
    joint_types = [link.joint.type for link in plant.variant.links]
    sensors = SensorModel(joint_types, m, period, sensor_options, seed, state[:n], pressures0)
    out = {key: [] for key in ("t", "q", "q_d", "u", "p", "status")}
    for k in range(steps):
        t = k * period
        q_d, dq_d, ddq_d = reference(t)
        if on_tick is not None:
            on_tick(t, state)
        q, dq = state[:n], state[n : 2 * n]
        pressures = state[2 * n : 2 * n + 4 * m].reshape(m, 4)[:, :2].ravel()
        q_m, dq_m, p_m = sensors.measure(q, dq, pressures)
        command, status = controller(q_m, dq_m, p_m, q_d, dq_d, ddq_d)
        out["t"].append(t)
        out["q"].append(q.copy())
        out["q_d"].append(q_d)
        out["u"].append(command)
        out["p"].append(pressures)
        out["status"].append(status)
        state = plant.step(state, command, period)
        if not np.all(np.isfinite(state)):
            raise FloatingPointError(f"the plant state became non-finite at t = {t:.3f} s")
        if progress is not None and k % 100 == 0:
            progress(t)
    return Trace(np.array(out["t"]), np.array(out["q"]), np.array(out["q_d"]), np.array(out["u"]),
                 np.array(out["p"]), np.array(out["status"]), plant.joint_names,
                 [a.name for a in plant.actuators])  # fmt: skip
