"""The 1 kHz loop: plant -> sensors -> controller -> valve commands -> plant.

One loop for every plant: an arm plant's state starts ``[q, dq, (p_a, p_b, ...) per
actuator]``; a plant with another layout or further sensors (the HSEA rig's spring
compression) says what its sensors see through ``sensed(state)`` and ``sensor_types``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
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
    signals: dict[str, np.ndarray] = field(default_factory=dict)  # probes and recorded outputs, per tick


class VdcLoopController:
    """The generated controller behind the loop's array interface."""

    def __init__(self, controller, joint_names, actuator_names, supply, tank, extra_sensors: Sequence[str] = ()):
        self.controller = recorded(controller)  # itself, unless a test-bench recording is active
        self.joints, self.actuators = joint_names, actuator_names
        self.supply, self.tank = supply, tank
        self.extra = tuple(extra_sensors)  # position channels after the joints; their rates are d<name>

    def __call__(self, q, dq, pressures, q_d, dq_d, ddq_d):
        sensors = {"p_s": self.supply, "p_t": self.tank}
        references = {}
        for j, name in enumerate(self.joints):
            sensors[f"q.{name}"], sensors[f"dq.{name}"] = q[j], dq[j]
            references.update({f"q_d.{name}": q_d[j], f"dq_d.{name}": dq_d[j], f"ddq_d.{name}": ddq_d[j]})
        for e, name in enumerate(self.extra, start=len(self.joints)):
            sensors[name], sensors[f"d{name}"] = q[e], dq[e]
        for k, name in enumerate(self.actuators):
            sensors[f"p_a.{name}"], sensors[f"p_b.{name}"] = pressures[2 * k], pressures[2 * k + 1]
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


def sensed(plant, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True positions, rates and chamber pressures the sensors measure: the plant's own
    ``sensed`` where it has one, else the arm layout (joints, then 4 states per actuator)."""
    own = getattr(plant, "sensed", None)
    if own is not None:
        return own(state)
    n, m = plant.n, len(plant.actuators)
    return state[:n], state[n : 2 * n], state[2 * n : 2 * n + 4 * m].reshape(m, 4)[:, :2].ravel()


def run(plant: ArmPlant, controller: Callable, reference: Callable, duration: float, q0,
        sensor_options: SensorOptions | None = None, seed: int = 0,
        progress: Callable[[float], None] | None = None,
        probes: Mapping[str, Callable[[np.ndarray], float]] | None = None,
        outputs: Sequence[str] = ()) -> Trace:  # fmt: skip
    """Close the loop for ``duration``; ``probes`` (name -> function of the plant state) and the
    controller ``outputs`` named are recorded every tick in ``Trace.signals``."""
    sensor_options = sensor_options or SensorOptions()
    period = 1.0 / plant.variant.control.rate_hz
    steps = int(round(duration / period))
    state = plant.initial_state(q0)
    n = plant.n
    positions0, _, pressures0 = sensed(plant, state)
    joint_types = getattr(plant, "sensor_types", None) or [link.joint.type for link in plant.variant.links]
    sensors = SensorModel(joint_types, len(plant.actuators), period, sensor_options, seed, positions0, pressures0)
    probes = dict(probes or {})
    out = {key: [] for key in ("t", "q", "q_d", "u", "p", "status", *probes, *outputs)}
    for k in range(steps):
        t = k * period
        q_d, dq_d, ddq_d = reference(t)
        positions, rates, pressures = sensed(plant, state)
        q_m, dq_m, p_m = sensors.measure(positions, rates, pressures)
        command, status = controller(q_m, dq_m, p_m, q_d, dq_d, ddq_d)
        out["t"].append(t)
        out["q"].append(state[:n].copy())
        out["q_d"].append(q_d)
        out["u"].append(command)
        out["p"].append(pressures)
        out["status"].append(status)
        for name, probe in probes.items():
            out[name].append(probe(state))
        for name in outputs:
            out[name].append(controller.last_outputs[name])
        state = plant.step(state, command, period)
        if not np.all(np.isfinite(state)):
            raise FloatingPointError(f"the plant state became non-finite at t = {t:.3f} s")
        if progress is not None and k % 100 == 0:
            progress(t)
    linear = tuple(link.joint.name for link in plant.variant.links if link.joint.type == "prismatic")
    return Trace(np.array(out["t"]), np.array(out["q"]), np.array(out["q_d"]), np.array(out["u"]),
                 np.array(out["p"]), np.array(out["status"]), plant.joint_names,
                 [a.name for a in plant.actuators], linear,
                 {name: np.array(out[name]) for name in (*probes, *outputs)})  # fmt: skip
