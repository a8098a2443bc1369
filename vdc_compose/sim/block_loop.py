"""The closed loop run in blocks of control periods by a small C driver (``loop_block.c``).

Python evaluates what depends only on time for a block of ticks ahead (the references, the
pressure noise of the seeded stream, the signals of a time-only ``on_tick`` hook), then one
C call runs the block: sensor model, the generated controller step (or the joint P
baseline, or the tip baseline), the compiled plant's period step, and the records. The
driver does exactly the operations of the Python loop (sim/closed_loop.run, the
reference), in the same order, so the traces are equal to the last bit (the tip baseline's
C law to rounding, see below). Blocks end at event ticks (``run(events=...)``), where
Python changes the plant or its parameters between two periods.

``plan`` says whether a run can take this path: a compiled plant with a period step, a plant
whose sensed channels are differences of state entries, and no per-tick hook that reads the
plant state. The generated controller in double precision and the joint P baseline run in
C, and so does P-I's tip baseline, as the small C law ``vdc_tip_law`` of the driver
(``TipLaw``: the chain's geometry, weights and gains as run-time data; its own kinematics
and 3 x 3 pseudo-inverse, so its commands equal the Python ``TipProportionalController``'s,
the reference, to rounding: tests/test_tip_law.py); any other controller (a test-bench
recording) is called back from the C every period. The driver library is built once and
kept in the build cache beside the plants.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import subprocess
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vdc_compose.runtime.build import CompileError, cached_library, compiler
from vdc_compose.sim.trajectories import reference_table

SOURCE = Path(__file__).with_name("loop_block.c")
COMPILE_FLAGS = ("-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-shared")
BLOCK_TICKS = 2000  # periods per C call (the references of a block are evaluated ahead)
MAX_CHANNELS = 64  # sensed positions, pressures and commands per plant (the driver's stack arrays)
_LONG = np.dtype(f"i{ctypes.sizeof(ctypes.c_long)}")
_DRIVER: dict[str, ctypes.CDLL] = {}

_P, _L, _D = ctypes.c_void_p, ctypes.c_long, ctypes.c_double


class _Block(ctypes.Structure):
    """``loop_block`` of loop_block.c, field by field."""

    _fields_ = [
        *[(name, _L) for name in ("ticks", "nx", "n_pos", "n_pres", "m")],
        *[(name, _P) for name in ("pos_i", "pos_j", "pos_c", "rate_i", "rate_j", "rate_c", "pres_i", "pres_j",
                                  "pres_c")],  # fmt: skip
        ("ideal", _L), ("period", _D), ("alpha", _D),
        *[(name, _P) for name in ("resolution", "previous", "vel1", "vel2", "pres1", "pres2", "noise")],
        ("kind", _L),
        *[(name, _P) for name in ("step", "c_state", "c_params", "c_sensors", "c_refs", "c_outputs", "c_status",
                                  "slot_q", "slot_dq", "slot_p")],  # fmt: skip
        ("n_extra", _L), ("slot_extra", _P), ("extra", _P),
        ("n_ref", _L), ("slot_ref", _P), ("refs", _P),
        ("u_index", _P), ("n_rec", _L), ("rec_index", _P), ("gains", _P), ("joint_of", _P), ("tip", _P),
        *[(name, _P) for name in ("python", "py_q", "py_dq", "py_p", "py_u", "py_status")],
        *[(name, _P) for name in ("plant", "arg", "res", "iw", "w")],
        ("advance", _L), ("time", _D), ("state", _P),
        *[(name, _P) for name in ("rec_state", "rec_pres", "rec_u", "rec_out", "rec_status")],
        ("failed", _L),
    ]  # fmt: skip


class _TipLawStruct(ctypes.Structure):
    """``tip_law`` of loop_block.c, field by field."""

    _fields_ = [
        ("n", _L), ("nj", _L),
        *[(name, _P) for name in ("parent", "q_index", "revolute", "axis", "rotation", "translation", "support")],
        ("point_joint", _L), ("point", _P), ("n_active", _L), ("active", _P), ("w_inv", _P), ("tcp_from_tip", _P),
        ("m", _L), ("gains", _P), ("joint_of", _P),
    ]  # fmt: skip


class TipLaw:
    """P-I's tip baseline (sim/tip_baseline.TipProportionalController) as the C law of the
    driver (loop_block.c ``vdc_tip_law``): its geometry, weights and gains as run-time data.
    ``command(q, x_d)`` calls it alone (tests); the block loop runs it as controller kind 3."""

    def __init__(self, data: Mapping):
        self._keep: list[np.ndarray] = []
        s = self.struct = _TipLawStruct()
        s.n, s.nj = int(data["n"]), len(data["parent"])
        data = {"active": [], "w_inv": [], "tcp_from_tip": np.zeros(3), "gains": [], "joint_of": [], **data}
        longs = ("parent", "q_index", "revolute", "support", "active", "joint_of")
        for name in ("parent", "q_index", "revolute", "axis", "rotation", "translation", "support", "point", "active",
                     "w_inv", "tcp_from_tip", "gains", "joint_of"):  # fmt: skip
            array = np.ascontiguousarray(np.asarray(data[name]).ravel(), dtype=_LONG if name in longs else float)
            self._keep.append(array)
            setattr(s, name, _address(array))
        s.point_joint, s.n_active, s.m = int(data["point_joint"]), len(data["active"]), len(data["gains"])
        if max(s.n, s.nj, s.n_active) > MAX_CHANNELS:
            raise ValueError(f"the C tip law takes at most {MAX_CHANNELS} joints")
        self.m = s.m

    def command(self, q, x_d) -> np.ndarray:
        """The valve commands at measured ``q`` for the TCP reference ``x_d``."""
        lib = driver()
        q = np.ascontiguousarray(q, dtype=float)
        x_d = np.ascontiguousarray(x_d, dtype=float)
        u = np.zeros(self.m)
        if q.size < self.struct.n or x_d.size != 3:
            raise ValueError(f"the tip law takes {self.struct.n} joint positions and a 3-vector x_d")
        if lib.vdc_tip_law(ctypes.byref(self.struct), _address(q), _address(x_d), _address(u)) != 0:
            raise RuntimeError("the C tip law failed")
        return u


def chain_points(chain: Mapping, qs: np.ndarray) -> np.ndarray:
    """The point of ``chain`` (kinematics.chain_data) for every row of ``qs`` (rows x n), by
    the forward kinematics of the C tip law."""
    law = TipLaw(chain)
    qs = np.ascontiguousarray(qs, dtype=float)
    if qs.ndim != 2 or qs.shape[1] < law.struct.n:
        raise ValueError(f"chain_points takes rows of {law.struct.n} joint positions")
    out = np.empty((qs.shape[0], 3))
    lib = driver()
    if lib.vdc_chain_points(ctypes.byref(law.struct), _address(qs), qs.shape[0], qs.shape[1], _address(out)) != 0:
        raise RuntimeError("the C forward kinematics failed")
    return out


def _driver_key() -> str:
    cc = compiler()
    try:
        version = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        version = ""
    text = json.dumps([SOURCE.read_text(), cc, version, COMPILE_FLAGS])
    return hashlib.sha256(text.encode()).hexdigest()


def driver() -> ctypes.CDLL:
    """The driver library: loaded once per process, built once into the build cache."""
    if "lib" in _DRIVER:
        return _DRIVER["lib"]
    cc = compiler()

    def build(out: Path) -> None:
        result = subprocess.run([cc, *COMPILE_FLAGS, str(SOURCE), "-o", str(out), "-lm"], capture_output=True,
                                text=True)  # fmt: skip
        if result.returncode != 0:
            raise CompileError(f"compiling the loop driver failed:\n{result.stderr.strip()}")

    path, _ = cached_library("plants", f"loop-{_driver_key()[:32]}.so", build)
    lib = ctypes.CDLL(str(path))
    lib.vdc_loop_block.restype = ctypes.c_long
    lib.vdc_loop_block.argtypes = [ctypes.POINTER(_Block)]
    lib.vdc_tip_law.restype = ctypes.c_long
    lib.vdc_tip_law.argtypes = [ctypes.POINTER(_TipLawStruct), _P, _P, _P]
    lib.vdc_chain_points.restype = ctypes.c_long
    lib.vdc_chain_points.argtypes = [ctypes.POINTER(_TipLawStruct), _P, _L, _L, _P]
    _DRIVER["lib"] = lib
    return lib


@dataclass(frozen=True)
class Channels:
    """Sensed signals as ``(state[i] - c) - state[j]`` (``j = -1``: ``state[i] - c``), the
    form of every plant's ``sensed``: positions, rates and chamber pressures."""

    positions: tuple[tuple[int, int, float], ...]
    rates: tuple[tuple[int, int, float], ...]
    pressures: tuple[tuple[int, int, float], ...]

    @staticmethod
    def arm(n: int, actuators: int) -> Channels:
        """The arm layout: joints, rates, then (p_a, p_b, spool, spool rate) per actuator."""
        pressures = tuple((2 * n + 4 * k + side, -1, 0.0) for k in range(actuators) for side in (0, 1))
        return Channels(tuple((i, -1, 0.0) for i in range(n)), tuple((n + i, -1, 0.0) for i in range(n)), pressures)

    def arrays(self, which: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows = getattr(self, which)
        return (np.array([r[0] for r in rows], dtype=_LONG), np.array([r[1] for r in rows], dtype=_LONG),
                np.array([r[2] for r in rows], dtype=float))  # fmt: skip


def channels_of(plant) -> Channels | None:
    """The plant's sensed channels: its own ``sensed_channels()``, the arm layout for a plant
    without its own ``sensed``, else None (the Python loop runs)."""
    own = getattr(plant, "sensed_channels", None)
    if own is not None:
        return own()
    if getattr(plant, "sensed", None) is not None:
        return None
    return Channels.arm(plant.n, len(plant.actuators))


def _address(array: np.ndarray) -> int:
    return array.ctypes.data


class BlockLoop:
    """One run's C driver: the buffers it writes and the maps from the loop's signals to the
    controller's slots. ``None`` from ``plan`` when the run needs the Python loop."""

    def __init__(self, plant, controller, channels: Channels, stepper, kind: int, hook_signals: bool, width: int):
        self.plant, self.controller, self.channels = plant, controller, channels
        self.stepper, self.kind, self.hook_signals = stepper, kind, hook_signals
        self.width = width  # entries of q_d (the joints, or e.g. a TCP for a Python controller)
        self._keep: list = []  # arrays whose addresses the block struct holds

    def _array(self, values, dtype=float) -> int:
        array = np.ascontiguousarray(values, dtype=dtype)
        self._keep.append(array)
        return _address(array)

    def run(self, state: np.ndarray, steps: int, period: float, sensors, reference: Callable,
            on_tick: Callable | None, outputs: Sequence[str], events: Mapping[int, Callable],
            progress: Callable[[float], None] | None) -> dict:  # fmt: skip
        """Close the loop for ``steps`` periods; the records as arrays (closed_loop.run's ``out``)."""
        lib = driver()
        b, ch = _Block(), self.channels
        nx, n_pos, n_pres = state.size, len(ch.positions), len(ch.pressures)
        m = len(self.plant.actuators)
        if max(n_pos, n_pres, m) > MAX_CHANNELS:
            raise ValueError(f"the loop driver takes at most {MAX_CHANNELS} channels")
        b.nx, b.n_pos, b.n_pres, b.m = nx, n_pos, n_pres, m
        for which, prefix in (("positions", "pos"), ("rates", "rate"), ("pressures", "pres")):
            for suffix, values in zip("ijc", ch.arrays(which)):
                setattr(b, f"{prefix}_{suffix}", self._array(values, values.dtype))
        b.ideal, b.period = int(sensors.options.ideal), period
        b.alpha = sensors.velocity_filter.alpha
        model = sensors  # its arrays are updated in place: the Python model stays in step
        model.previous = np.ascontiguousarray(model.previous, dtype=float)
        for f in (model.velocity_filter, model.pressure_filter):
            f.stage1, f.stage2 = (np.ascontiguousarray(s, dtype=float).copy() for s in (f.stage1, f.stage2))
        b.resolution = self._array(model.resolution)
        b.previous = _address(model.previous)
        b.vel1, b.vel2 = _address(model.velocity_filter.stage1), _address(model.velocity_filter.stage2)
        b.pres1, b.pres2 = _address(model.pressure_filter.stage1), _address(model.pressure_filter.stage2)
        b.kind = self.kind
        c_outputs = None
        if self.kind == 0:
            c_outputs = self._controller_slots(b)
        elif self.kind == 1:
            b.gains = self._array(self.controller.gains)
            b.joint_of = self._array(self.controller.joint_of_actuator, _LONG)
            b.n_ref = 3 * self.width
        elif self.kind == 3:
            b.tip = ctypes.addressof(self.tip_law.struct)
            b.n_ref = 3  # the TCP's x_d per tick (_ahead)
        else:
            b.n_ref = 3 * self.width
            callback = self._python_controller(b, n_pos, n_pres, m, period, on_tick, outputs)
        call, owner = self.stepper
        advance = owner is not None
        b.plant = ctypes.cast(call.fn, ctypes.c_void_p).value
        b.arg, b.res = ctypes.addressof(call.arg), ctypes.addressof(call.res)
        b.iw, b.w = ctypes.addressof(call.iw), ctypes.addressof(call.w)
        b.advance = int(advance)
        b.time = float(owner.time) if advance else 0.0
        live = np.ascontiguousarray(state, dtype=float).copy()
        b.state = _address(live)
        n_rec = len(outputs)
        self._outputs = rec = {
            "state": np.empty((steps, nx)), "p": np.empty((steps, n_pres)), "u": np.empty((steps, m)),
            "out": np.empty((steps, max(n_rec, 1))), "status": np.empty(steps, dtype=np.int64),
            "q_d": np.empty((steps, self.width))}  # fmt: skip
        if self.kind == 0:
            names = self.controller.controller.output_names
            b.n_rec = n_rec
            b.rec_index = self._array([names.index(name) for name in outputs], _LONG)
        noise_std = sensors.options.pressure_noise_std
        starts = sorted({0, *[k for k in events if 0 < k < steps]})
        bounds = []
        for s, e in zip(starts, [*starts[1:], steps]):
            bounds += [(k, min(k + BLOCK_TICKS, e)) for k in range(s, e, BLOCK_TICKS)]
        for k0, k1 in bounds:
            if k0 in events:
                events[k0](k0 * period, live)
            ticks = k1 - k0
            refs, extra = self._ahead(k0, k1, period, reference, on_tick, rec["q_d"])
            noise = (np.zeros((ticks, n_pres)) if sensors.options.ideal
                     else sensors.rng.normal(0.0, noise_std, (ticks, n_pres)))  # fmt: skip
            b.ticks = ticks
            b.refs, b.extra, b.noise = _address(refs), _address(extra), _address(noise)
            b.rec_state, b.rec_pres = _address(rec["state"][k0:]), _address(rec["p"][k0:])
            b.rec_u, b.rec_out = _address(rec["u"][k0:]), _address(rec["out"][k0:])
            b.rec_status = _address(rec["status"][k0:])
            self._block = (k0, refs)
            if self.kind == 2 and callback.table is not None:
                self._tick_table = callback.table(np.arange(k0, k1) * period)
            done = self._drive(lib, b)
            if self.kind == 2 and callback.error is not None:
                raise callback.error
            if done < 0:
                raise RuntimeError(f"the loop driver failed ({done}) at tick {k0}")
            if b.failed >= 0:
                t = (k0 + b.failed) * period
                raise FloatingPointError(f"the plant state became non-finite at t = {t:.3f} s")
            if progress is not None:
                for k in range(k0 + (-k0) % 100, k1, 100):
                    progress(k * period)
        if advance:
            owner.time = b.time
        state[...] = live
        if c_outputs is not None:
            self._publish_last_outputs(c_outputs)
        return rec

    def _python_controller(self, b: _Block, n_pos: int, n_pres: int, m: int, period: float, on_tick,
                           outputs: Sequence[str]):  # fmt: skip
        """The callback of a controller in Python: at tick ``k`` the hook (time only) sets
        the tick's signals, the controller gets the measured signals and the references, as
        in the Python loop, and its command goes back to the C."""
        q, dq, p, u, status = np.zeros(n_pos), np.zeros(n_pos), np.zeros(n_pres), np.zeros(m), np.zeros(1, np.int64)
        for name, array in (("py_q", q), ("py_dq", dq), ("py_p", p), ("py_u", u), ("py_status", status)):
            self._keep.append(array)
            setattr(b, name, _address(array))
        controller, n = self.controller, self.width
        signals = getattr(controller, "tick", None)  # the TickSignals the hook writes, by convention
        table = getattr(on_tick, "table", None) if hasattr(signals, "references") else None

        def call(k: int) -> int:
            try:
                k0, refs = self._block
                tick = k0 + k
                if table is not None:  # the hook's signals of this tick, from its table of the block
                    sensors, references = self._tick_table
                    signals.sensors.update({name: values[k] for name, values in sensors.items()})
                    if references is not None:
                        signals.references = {name: values[k] for name, values in references.items()}
                elif on_tick is not None:
                    on_tick(tick * period, None)
                row = refs[k]
                command, code = controller(q.copy(), dq.copy(), p.copy(), row[:n].copy(), row[n : 2 * n].copy(),
                                           row[2 * n :].copy())  # fmt: skip
                u[:] = command
                status[0] = code
                for c, name in enumerate(outputs):
                    self._outputs["out"][tick, c] = controller.last_outputs[name]
                return 0
            except BaseException as error:  # noqa: BLE001 -- re-raised after the C call returns
                call.error = error
                return 1

        call.error = None
        call.table = table
        function = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_long)(call)
        self._keep.append(function)
        b.python = ctypes.cast(function, ctypes.c_void_p).value
        return call

    def _drive(self, lib: ctypes.CDLL, b: _Block) -> int:
        """One C call: the block's periods (a method, so a benchmark can time it)."""
        return lib.vdc_loop_block(ctypes.byref(b))

    def _controller_slots(self, b: _Block):
        """Sensor, reference and output slots of the generated controller in the driver."""
        loop = self.controller
        c = loop.controller
        sensors, refs, out = c._Sensors(), c._References(), c._Outputs()
        self._keep += [sensors, refs, out]
        slots = self.slots
        view = np.frombuffer(sensors, dtype=np.float64, count=len(c.sensor_names))
        for name, value in slots["constants"].items():
            view[c.sensor_names.index(name)] = value
        b.step = ctypes.cast(c._step, ctypes.c_void_p).value
        b.c_state, b.c_params = ctypes.addressof(c._state), ctypes.addressof(c.params)
        b.c_sensors, b.c_refs, b.c_outputs = (ctypes.addressof(x) for x in (sensors, refs, out))
        b.c_status = ctypes.addressof(out) + type(out).status.offset
        b.slot_q, b.slot_dq = self._array(slots["q"], _LONG), self._array(slots["dq"], _LONG)
        b.slot_p = self._array(slots["p"], _LONG)
        b.n_extra, b.slot_extra = len(slots["extra"]), self._array(slots["extra"], _LONG)
        b.n_ref, b.slot_ref = len(slots["refs"]), self._array(slots["refs"], _LONG)
        b.u_index = self._array([c.output_names.index(f"u.{a}") for a in loop.actuators], _LONG)
        return out

    def _publish_last_outputs(self, out) -> None:
        loop = self.controller
        names = loop.controller.output_names
        values = np.frombuffer(out, dtype=np.float64, count=len(names)).tolist()
        loop._named = {**dict(zip(names, values)), "status": int(out.status)}

    def _ahead(self, k0: int, k1: int, period: float, reference: Callable, on_tick,
               q_d_out: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The block's references and hook sensors, tick by tick as the Python loop has them."""
        ticks = k1 - k0
        times = np.arange(k0, k1) * period
        joint_refs = np.concatenate(reference_table(reference, times), axis=1)
        slots = getattr(self, "slots", None)
        extra_names = slots["extra_names"] if slots else []
        ref_names = slots["ref_names"] if slots else None
        extra, tick_refs = np.empty((ticks, len(extra_names))), None
        if ref_names is not None:
            tick_refs = np.empty((ticks, len(ref_names)))
        table = getattr(on_tick, "table", None)
        if self.kind == 3:  # the tip law reads the TCP's x_d the hook's table gives
            q_d_out[k0:k1] = joint_refs[:, : self.width]
            refs = on_tick.table(times)[1]
            return np.column_stack([refs[f"x_d.tcp.{axis}"] for axis in "xyz"]), extra
        if not (extra_names or ref_names):  # the hook sets nothing the C fills (a Python controller: called there)
            pass
        elif table is not None:
            sensors, refs = table(times)
            for c, name in enumerate(extra_names):
                extra[:, c] = sensors[name]
            for c, name in enumerate(ref_names or ()):
                tick_refs[:, c] = refs[name]
        else:
            tick = self.controller.tick
            for r, t in enumerate(times.tolist()):
                on_tick(t, None)
                extra[r] = [tick.sensors[name] for name in extra_names]
                if tick_refs is not None:
                    tick_refs[r] = [tick.references[name] for name in ref_names]
        q_d_out[k0:k1] = joint_refs[:, : self.width]
        return (tick_refs if tick_refs is not None else joint_refs), extra


def plan(plant, controller, on_tick, kind: int, width: int) -> BlockLoop | None:
    """The C driver for this run, or None when it needs the Python loop (see the module text).
    ``kind`` (closed_loop.run decides it): 0 the generated controller behind
    ``VdcLoopController`` in double precision, 1 the joint P baseline, 2 another controller,
    called back in Python every period, 3 the tip baseline (``controller.tip_law()``, a
    ``TipLaw``; called back as kind 2 when the hook gives no table of TCP references); ``width``: entries of the reference's ``q_d``."""
    if on_tick is not None and not getattr(on_tick, "time_only", False):
        return None
    if width != plant.n and kind != 2:  # not joint references: only a Python controller reads them
        return None
    stepper = getattr(plant, "block_stepper", None)
    stepper = stepper() if stepper is not None else None
    channels = channels_of(plant)
    if stepper is None or channels is None:
        return None
    if kind == 1 and on_tick is None:
        return BlockLoop(plant, controller, channels, stepper, 1, False, width)
    if kind == 3:  # the tip baseline in C: x_d from the hook's table, the joints as the first positions
        table = getattr(on_tick, "table", None)
        if table is not None and len(channels.positions) >= plant.n and table(np.zeros(1))[1] is not None:
            try:
                law = controller.tip_law()
            except (NotImplementedError, ValueError):  # a chain the C law does not take: called back
                law = None
            if law is not None:
                loop = BlockLoop(plant, controller, channels, stepper, 3, True, width)
                loop.tip_law = law
                return loop
        kind = 2
    slots = _slots(controller, channels, on_tick) if kind == 0 else None
    if slots is None:  # a controller in Python (or one the C cannot fill): called back per period
        return BlockLoop(plant, controller, channels, stepper, 2, on_tick is not None, width)
    loop = BlockLoop(plant, controller, channels, stepper, 0, on_tick is not None, width)
    loop.slots = slots
    return loop


def _slots(loop, channels: Channels, on_tick) -> dict | None:
    """Where every sensor and reference of the generated controller comes from, as the dict
    path of ``VdcLoopController`` names them; None when one has no source here."""
    c = loop.controller
    tick = loop.tick
    hook_sensors: list[str] = []
    hook_refs: list[str] | None = None
    if on_tick is not None:
        if tick is None:
            return None
        on_tick(0.0, None)  # the names it sets (a time-only hook: the same every tick)
        hook_sensors = list(tick.sensors)
        hook_refs = None if tick.references is None else list(tick.references)
    positions = [f"q.{j}" for j in loop.joints] + list(loop.extra)
    rates = [f"dq.{j}" for j in loop.joints] + [f"d{name}" for name in loop.extra]
    pressures = [f"p_{side}.{a}" for a in loop.actuators for side in "ab"]
    if len(positions) != len(channels.positions) or len(pressures) != len(channels.pressures):
        return None
    index = {name: i for i, name in enumerate(c.sensor_names)}
    source = {**{n: ("q", i) for i, n in enumerate(positions)}, **{n: ("dq", i) for i, n in enumerate(rates)},
              **{n: ("p", i) for i, n in enumerate(pressures)}, "p_s": ("const", loop.supply),
              "p_t": ("const", loop.tank), **{n: ("extra", i) for i, n in enumerate(hook_sensors)}}  # fmt: skip
    if set(index) != set(source):
        return None
    slots = {"q": [-1] * len(positions), "dq": [-1] * len(rates), "p": [-1] * len(pressures), "extra": [],
             "constants": {}, "extra_names": hook_sensors, "ref_names": hook_refs}  # fmt: skip
    for name, (where, i) in source.items():
        if where == "const":
            slots["constants"][name] = float(i)
        elif where == "extra":
            slots["extra"].append(index[name])
        else:
            slots[where][i] = index[name]
    ref_names = hook_refs
    if ref_names is None:
        ref_names = [f"{kind}.{j}" for kind in ("q_d", "dq_d", "ddq_d") for j in loop.joints]
    if sorted(ref_names) != sorted(c.reference_names):
        return None
    slots["refs"] = [c.reference_names.index(name) for name in ref_names]
    return slots
