"""The 1 kHz loop: plant -> sensors -> controller -> valve commands -> plant.

One loop for every plant: an arm plant's state starts ``[q, dq, (p_a, p_b, ...) per
actuator]``; a plant with another layout or further sensors (the HSEA rig's spring
compression) says what its sensors see through ``sensed(state)`` and ``sensor_types``.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Mapping, Sequence
from contextvars import ContextVar
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from vdc_compose.sim.plant import ArmPlant
from vdc_compose.sim.recording import recorded
from vdc_compose.sim.sensors import SensorModel, SensorOptions

# "auto": blocks of periods in C where the run allows (sim/block_loop.py), else the Python
# loop; "python": always the Python loop (the reference; ``simulate --python-loop``).
LOOP_KIND: ContextVar[str] = ContextVar("loop_kind", default="auto")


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


@dataclass
class TickSignals:
    """Signals of the current tick beyond joints and pressures, set by ``run``'s ``on_tick``:
    further sensors (e.g. the platform's IMU) and, for Cartesian controllers, the references
    that replace the joint references."""

    sensors: dict[str, float] = field(default_factory=dict)
    references: dict[str, float] | None = None


class VdcLoopController:
    """The generated controller behind the loop's array interface."""

    def __init__(self, controller, joint_names, actuator_names, supply, tank, tick: TickSignals | None = None,
                 extra_sensors: Sequence[str] = ()):  # fmt: skip
        self.controller = recorded(controller)  # itself, unless a test-bench recording is active
        self.joints, self.actuators = joint_names, actuator_names
        self.supply, self.tank = supply, tank
        self.extra = tuple(extra_sensors)  # position channels after the joints; their rates are d<name>
        self.tick = tick  # extra sensors / TCP references: then the names differ and the dict path runs
        self._fast = self._fast_path()
        self._named = None  # outputs of the latest step by name (None: built from the fast path's views)

    def _fast_path(self):
        """Preallocated C structs with NumPy views and the index maps between the loop's arrays
        and the manifest's signal order: no dict, no struct per step (the profile's largest
        Python cost). None when the dict path must run (a recording, single precision, or
        sensors this loop does not provide: the dict path then names them)."""
        from vdc_compose.runtime.controller import Controller

        c = self.controller
        if type(c) is not Controller or c.real != "double":
            return None
        given = ["p_s", "p_t", *[f"q.{j}" for j in self.joints], *[f"dq.{j}" for j in self.joints],
                 *[f"p_{side}.{a}" for a in self.actuators for side in "ab"]]  # fmt: skip
        references = [f"{kind}.{j}" for kind in ("q_d", "dq_d", "ddq_d") for j in self.joints]
        if sorted(given) != sorted(c.sensor_names) or sorted(references) != sorted(c.reference_names):
            return None
        sensors, refs, out = c._Sensors(), c._References(), c._Outputs()
        views = [np.frombuffer(x, dtype=np.float64, count=k) for x, k in
                 ((sensors, len(given)), (refs, len(references)), (out, len(c.output_names)))]  # fmt: skip
        sensor_index = np.array([c.sensor_names.index(name) for name in given])
        reference_index = np.array([c.reference_names.index(name) for name in references])
        u_index = np.array([c.output_names.index(f"u.{a}") for a in self.actuators])
        views[0][sensor_index[:2]] = self.supply, self.tank
        args = (c._state, ctypes.byref(c.params), ctypes.byref(sensors), ctypes.byref(refs), ctypes.byref(out))
        return SimpleNamespace(views=views, sensors=sensor_index[2:], references=reference_index, u=u_index,
                               out=out, args=args, step=c._step)  # fmt: skip

    def __call__(self, q, dq, pressures, q_d, dq_d, ddq_d):
        f = self._fast
        tick = self.tick
        if f is None or (tick is not None and (tick.sensors or tick.references is not None)):
            return self._dict_step(q, dq, pressures, q_d, dq_d, ddq_d)
        sensors, references, outputs = f.views
        sensors[f.sensors] = np.concatenate((q, dq, pressures))
        references[f.references] = np.concatenate((q_d, dq_d, ddq_d))
        f.step(*f.args)
        self._named = None  # last_outputs of this step: built when asked for
        return outputs[f.u].copy(), int(f.out.status)

    @property
    def last_outputs(self) -> dict:
        """Every output of the latest step by signal name, plus ``status`` (diagnostics)."""
        if self._named is None:
            names = self.controller.output_names
            self._named = {**dict(zip(names, self._fast.views[2].tolist())), "status": int(self._fast.out.status)}
        return self._named

    def _dict_step(self, q, dq, pressures, q_d, dq_d, ddq_d):
        sensors = {"p_s": self.supply, "p_t": self.tank}
        references = {}
        for j, name in enumerate(self.joints):
            sensors[f"q.{name}"], sensors[f"dq.{name}"] = q[j], dq[j]
            references.update({f"q_d.{name}": q_d[j], f"dq_d.{name}": dq_d[j], f"ddq_d.{name}": ddq_d[j]})
        for e, name in enumerate(self.extra, start=len(self.joints)):
            sensors[name], sensors[f"d{name}"] = q[e], dq[e]
        for k, name in enumerate(self.actuators):
            sensors[f"p_a.{name}"], sensors[f"p_b.{name}"] = pressures[2 * k], pressures[2 * k + 1]
        if self.tick is not None:
            sensors.update(self.tick.sensors)
            if self.tick.references is not None:
                references = self.tick.references
        out = self.controller.step(sensors, references)
        self._named = out  # diagnostics (adapted parameters) of the latest step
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


def tick_count(duration: float, rate_hz: float) -> int:
    """Control periods in a run of ``duration`` seconds (the trace's number of samples)."""
    return int(round(duration * rate_hz))


def run(plant: ArmPlant, controller: Callable, reference: Callable, duration: float, q0,
        sensor_options: SensorOptions | None = None, seed: int = 0,
        progress: Callable[[float], None] | None = None,
        probes: Mapping[str, Callable[[np.ndarray], float]] | None = None,
        outputs: Sequence[str] = (),
        on_tick: Callable[[float, np.ndarray], None] | None = None,
        events: Mapping[int, Callable[[float, np.ndarray], None]] | None = None) -> Trace:  # fmt: skip
    """Close the loop for ``duration`` s from ``q0``; ``probes`` (name -> function of the plant
    state) and the controller ``outputs`` named are recorded every tick in ``Trace.signals``;
    ``on_tick(t, state)`` is called at the start of every period (before the sensors are
    read), e.g. to update ``TickSignals``; a hook with ``time_only = True`` reads only ``t``
    (the block loop calls it ahead, with ``state`` None). ``events``: tick -> ``f(t, state)``
    called between periods, before tick ``k`` (a plant parameter change: the state may be
    changed in place). Runs in blocks of periods in C (sim/block_loop.py) where the plant,
    the controller and the hook allow, else tick by tick in Python (``LOOP_KIND``)."""
    sensor_options = sensor_options or SensorOptions()
    period = 1.0 / plant.variant.control.rate_hz
    steps = tick_count(duration, plant.variant.control.rate_hz)
    state = plant.initial_state(q0)
    n = plant.n
    positions0, _, pressures0 = sensed(plant, state)
    joint_types = getattr(plant, "sensor_types", None) or [link.joint.type for link in plant.variant.links]
    sensors = SensorModel(joint_types, len(plant.actuators), period, sensor_options, seed, positions0, pressures0)
    probes = dict(probes or {})
    events = dict(events or {})
    fast = None
    if LOOP_KIND.get() != "python":
        from vdc_compose.sim import block_loop

        width = np.size(reference(0.0)[0])  # a function of time: asking it ahead changes nothing
        fast = block_loop.plan(plant, controller, on_tick, _controller_kind(controller), width)
    if fast is not None:
        rec = fast.run(state, steps, period, sensors, reference, on_tick, outputs, events, progress)
        out = {"t": np.arange(steps) * period, "q": rec["state"][:, :n].copy(), "q_d": rec["q_d"],
               "u": rec["u"], "p": rec["p"], "status": rec["status"]}  # fmt: skip
        for name, probe in probes.items():
            out[name] = np.array([probe(row) for row in rec["state"]])
        for i, name in enumerate(outputs):
            out[name] = rec["out"][:, i].copy()
    else:
        out = _python_loop(plant, controller, reference, steps, period, state, sensors, progress, probes, outputs,
                           on_tick, events)  # fmt: skip
    linear = tuple(link.joint.name for link in plant.variant.links if link.joint.type == "prismatic")
    return Trace(np.asarray(out["t"]), np.asarray(out["q"]), np.asarray(out["q_d"]), np.asarray(out["u"]),
                 np.asarray(out["p"]), np.asarray(out["status"]), plant.joint_names,
                 [a.name for a in plant.actuators], linear,
                 {name: np.asarray(out[name]) for name in (*probes, *outputs)})  # fmt: skip


def _controller_kind(controller) -> int:
    """What the C blocks can do with ``controller``: 0 step the generated C, 1 the joint P
    baseline, 2 call it back in Python, 3 the tip baseline's C law (block_loop.plan)."""
    from vdc_compose.runtime.controller import Controller

    if type(controller) is ProportionalController:
        return 1
    if callable(getattr(controller, "tip_law", None)):
        return 3
    inner = getattr(controller, "controller", None)
    if type(controller) is VdcLoopController and type(inner) is Controller and inner.real == "double":
        return 0
    return 2


def _python_loop(plant, controller, reference, steps, period, state, sensors, progress, probes, outputs, on_tick,
                 events) -> dict:  # fmt: skip
    """The reference loop, tick by tick in Python: the records as arrays."""
    n = plant.n
    out = {key: [] for key in ("t", "q", "q_d", "u", "p", "status", *probes, *outputs)}
    for k in range(steps):
        t = k * period
        if k in events:
            events[k](t, state)
        q_d, dq_d, ddq_d = reference(t)
        if on_tick is not None:
            on_tick(t, state)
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
    return {key: np.array(values) for key, values in out.items()}


def vdc_loop(generated, variant, adapt: bool = False, real: str = "double") -> VdcLoopController:
    """The controller composed in ``generated`` for ``variant`` in the loop, at its default
    parameters (every adaptation group on when ``adapt``); for tests and benchmarks."""
    from vdc_compose import Controller

    controller = Controller(generated, real=real)
    if adapt:
        for p in controller.manifest["parameters"]:
            if p["field"].endswith("_adapt"):
                controller.set_param(p["name"], 1.0)
    if controller.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    hyd = variant.hydraulics
    return VdcLoopController(controller, [link.joint.name for link in variant.links],
                             [a.name for a in variant.actuators], hyd.supply_pressure, hyd.tank_pressure)  # fmt: skip
