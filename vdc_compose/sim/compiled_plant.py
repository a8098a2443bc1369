"""The plant compiled: one control period (every RK4 substep and pressure clamp) as one
CasADi function, generated to C, built with the system compiler and called through ctypes.

Same equations as ``ArmPlant`` (sim/plant.py): the hydraulics of ``ArmPlant.cylinder``
written with ``if_else`` (spool saturation, orifice branches, end stops), the kinds'
transmissions in symbolic form, passive-joint viscous friction, and rigid-body forward
dynamics derived in ``sim/forward_dynamics.py`` (RNEA + mass matrix + Cholesky, checked
against Pinocchio's ABA).

One library per topology: every physical number (link masses, first moments, inertias,
joint placements, gravity, cylinder, valve and friction constants, supply and tank
pressure, the ``PlantOptions`` values) is an entry of the run-time parameter vector ``p``
that a ``Tape`` packs per plant instance, without CasADi. The C depends only on what the
tape cannot vary: joint kinds and axes, the tree, the actuator kinds and the joints they
drive, the substeps, the plant model, and which numbers are exactly zero or infinite
(those fold into the expressions). The library is found by ``topology_key`` (a digest of
that description, of the plant generator's own sources, the CasADi version and the
compiler), first in this process, then in the build cache (runtime/build.py): a second
sample of a topology loads it without a graph, codegen or compile.

Benchmark, both plants side by side in one run:
    python -m vdc_compose.sim.compiled_plant --bench variants/hiab033_arm.yaml
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import logging
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np

from vdc_compose.kinds.protocol import CASADI_MATH, PYTHON_MATH
from vdc_compose.kinds.registry import kind_of
from vdc_compose.runtime.build import CompileError, cached_library, compiler
from vdc_compose.sim.forward_dynamics import TreeDynamics
from vdc_compose.sim.plant import ArmPlant

log = logging.getLogger(__name__)

COMPILE_FLAGS = ("-O2", "-fno-math-errno", "-fPIC", "-shared")
_LIBRARIES: dict[Path, ctypes.CDLL] = {}  # loaded once per process
_BY_TOPOLOGY: dict[str, _Library] = {}  # topology key -> its loaded library, per process
COMPILES = {"count": 0}  # plant libraries compiled by this process (tests, sweeps, benchmarks)
FUNCTIONS = ("plant_derivatives", "plant_step")


class PlantBuildError(CompileError):
    """The compiled plant cannot be built for this variant (no silent Python fallback); the
    command line reports it as a compile error (exit 1), the message names --plant python."""


class Tape:
    """The plant's physical numbers in the order the model reads them: each one a symbol of
    the parameter vector (``symbolic``) or its float (packing); zeros are constants of the
    expressions and part of the layout, i.e. of the topology; non-finite values are refused."""

    def __init__(self, symbolic: bool):
        self.symbolic = symbolic
        self.layout: list[tuple] = []  # (path, "p" or the constant's repr), in read order
        self.values: list[float] = []
        self.symbols: list = []
        self._entries: dict[tuple, object] = {}

    def __call__(self, path: tuple, value: float, varies: bool = False):
        """The entry ``path`` at ``value``; ``varies``: a parameter even when zero (a value
        that changes during a run, such as the payload mass)."""
        if path in self._entries:
            return self._entries[path]
        value = float(value)
        if not math.isfinite(value):
            raise PlantBuildError(f"compiled plant: parameter {'.'.join(map(str, path))} is {value}; the "
                                  "compiled plant takes finite numbers (use --plant python)")  # fmt: skip
        if value == 0.0 and not varies:
            self.layout.append((path, repr(value)))
            out = ca.SX(value) if self.symbolic else value
        else:
            self.layout.append((path, "p"))
            self.values.append(value)
            out = value
            if self.symbolic:
                out = ca.SX.sym(f"p_{len(self.values) - 1}")
                self.symbols.append(out)
        self._entries[path] = out
        return out

    @property
    def math(self):
        """The functions the kinds' plant parts compute with on this tape."""
        return CASADI_MATH if self.symbolic else PYTHON_MATH

    def vector(self) -> ca.SX:
        return ca.vertcat(*self.symbols) if self.symbols else ca.SX(0, 1)


class _Fields:
    """A read-only view of a model object whose numbers are read through a ``Tape``."""

    def __init__(self, obj, tape: Tape, path: tuple):
        self._obj, self._tape, self._path = obj, tape, path

    def __getattr__(self, name: str):
        return _through(getattr(self._obj, name), self._tape, (*self._path, name))


def _through(value, tape: Tape, path: tuple):
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return tape(path, value)
    if isinstance(value, (tuple, list)):
        return type(value)(_through(v, tape, (*path, i)) for i, v in enumerate(value))
    if isinstance(value, np.ndarray):
        return [_through(float(v), tape, (*path, i)) for i, v in enumerate(value.ravel())]
    return _Fields(value, tape, path)


def transmission(actuator, tape: Tape | None = None):
    """``q -> (x, dx/dq)`` of ``actuator``: its kind's plant part on ``tape`` (its numbers
    as parameters), in CasADi when ``tape`` is None or symbolic."""
    plant = _plant_part(actuator)
    if plant is None:
        raise PlantBuildError(
            f"compiled plant: no symbolic transmission for actuator '{actuator.name}' of kind "
            f"'{actuator.kind}'; simulate with --plant python (the Python reference plant)"
        )
    if tape is None:
        return plant(actuator, CASADI_MATH).position
    return plant(_Fields(actuator, tape, ("spec",)), tape.math).position


def _plant_part(actuator):
    """The plant part of the actuator's registered kind; None for an unregistered one."""
    try:
        return kind_of(actuator).plant
    except LookupError:
        return None


def _root(dp):
    return ca.sign(dp) * ca.sqrt(ca.fabs(dp))


def symbolic_valve(command, spool, spool_rate, omega, zeta, coefficient, p_a, p_b, supply, tank):
    """``sim.plant.valve_flows`` in CasADi: ``(q_a, q_b, spool rate, spool acceleration)``."""
    spool_acc = omega**2 * (command - spool) - 2 * zeta * omega * spool_rate
    held = ca.logic_or(ca.logic_and(spool >= 1, spool_acc > 0), ca.logic_and(spool <= -1, spool_acc < 0))
    spool_acc = ca.if_else(held, 0.0, spool_acc)
    spool_rate = ca.if_else(held, 0.0, spool_rate)
    u = ca.fmin(ca.fmax(spool, -1.0), 1.0)
    c = coefficient
    opening = u >= 0
    # the branch selects the pressure drop, one root per chamber (SX evaluates both branches
    # of an if_else: the same flows, half the roots)
    q_a = c * u * _root(ca.if_else(opening, supply - p_a, p_a - tank))
    q_b = -c * u * _root(ca.if_else(opening, p_b - tank, supply - p_b))
    return q_a, q_b, spool_rate, spool_acc


def symbolic_end_stop(x, v, stroke, o):
    """``sim.plant.end_stop_force`` in CasADi (``o``: the options' stiffness and damping)."""
    return ca.if_else(
        x < 0,
        o.end_stop_stiffness * (-x) - o.end_stop_damping * ca.fmin(v, 0.0),
        ca.if_else(x > stroke, -o.end_stop_stiffness * (x - stroke) - o.end_stop_damping * ca.fmax(v, 0.0), 0.0),
    )


def _generator_digest() -> str:
    """sha256 of the plant generator's own sources (sim/ plants, forward dynamics, the kinds'
    plant parts), the CasADi version, the compiler and its flags: part of every topology key."""
    if "generator" not in _DIGESTS:
        root = Path(__file__).resolve().parent
        digest = hashlib.sha256()
        files = sorted([*root.glob("compiled_*.py"), root / "forward_dynamics.py", root / "plant.py",
                        *root.parent.joinpath("kinds").glob("*.py")])  # fmt: skip
        for path in files:
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
        cc = compiler()
        try:
            version = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30).stdout
        except (OSError, subprocess.SubprocessError):
            version = ""
        digest.update(json.dumps([ca.__version__, cc, version, COMPILE_FLAGS]).encode())
        _DIGESTS["generator"] = digest.hexdigest()
    return _DIGESTS["generator"]


_DIGESTS: dict[str, str] = {}


def topology_key(description: dict, layout: list) -> str:
    """The library's name: sha256 of the topology ``description``, the parameter ``layout``
    (which number goes where, which are constants) and the generator digest."""
    text = json.dumps([description, [[list(map(str, path)), kind] for path, kind in layout], _generator_digest()])
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass
class _Library:
    path: Path
    cdll: ctypes.CDLL
    compiled_now: bool  # compiled when first loaded in this process (False: build-cache hit)
    parameters: int

    def sizes(self, name: str) -> tuple[int, int, int, int]:
        """``(sz_arg, sz_res, sz_iw, sz_w)`` of ``name`` from its generated ``_work`` function."""
        out = [ctypes.c_longlong() for _ in range(4)]
        work = getattr(self.cdll, f"{name}_work")
        work.restype = ctypes.c_int
        if work(*[ctypes.byref(v) for v in out]) != 0:
            raise RuntimeError(f"compiled plant: {name}_work failed")
        return tuple(v.value for v in out)


def _library(key: str, generate, parameters: int, stem: str) -> tuple[_Library, bool]:
    """The library of topology ``key``; ``generate()`` writes its C source, called only when
    neither this process nor the build cache has it. Returns it and whether it was new here."""
    found = _BY_TOPOLOGY.get(key)
    if found is not None:
        return found, False
    cc = compiler()

    def build(out: Path) -> None:
        source = generate()
        c_file = out.with_name("plant.c")
        c_file.write_text(source)
        result = subprocess.run([cc, *COMPILE_FLAGS, str(c_file), "-o", str(out), "-lm"], capture_output=True,
                                text=True)  # fmt: skip
        if result.returncode != 0:
            raise CompileError(f"compiling the plant of {stem} failed:\n{result.stderr.strip()}")
        COMPILES["count"] += 1

    path, built = cached_library("plants", f"plant-{key[:32]}.so", build)
    cdll = _LIBRARIES.get(path)
    if cdll is None:
        cdll = _LIBRARIES[path] = ctypes.CDLL(str(path))
    library = _BY_TOPOLOGY[key] = _Library(path, cdll, built, parameters)
    return library, True


class CompiledMixin:
    """The part every compiled plant shares: pack the parameters, find or build the library
    of the topology, call its functions. A plant defines ``read_parameters(tape)`` (every
    number the model uses, read through the tape), ``topology()``, ``plant_functions(p)``
    (the CasADi functions with ``p`` as their last input) and ``state_size()``."""

    timed = True  # plant_derivatives takes the time (prescribed motion) before p

    def _attach(self, commands: int) -> None:
        start = time.perf_counter()
        self.nx = self.state_size()
        tape = Tape(symbolic=False)
        self.read_parameters(tape)
        self.parameters = np.array(tape.values, dtype=float)
        self._layout = tape.layout
        stem = self.variant.name
        try:
            self.topology_key = topology_key(self.topology(), tape.layout)
            library, new = _library(self.topology_key, self._generate_source, len(tape.values), stem)
        except PlantBuildError:
            raise
        except CompileError as error:
            raise PlantBuildError(f"{error}\nsimulate with --plant python to use the Python reference plant") from None
        self.library_path = library.path
        self.compiled_now = new and library.compiled_now  # this plant compiled it (False: loaded, or in memory)
        self.build_seconds = time.perf_counter() - start  # pack + (codegen + compile, or cache lookup)
        self._library = library.cdll
        self._sizes = {name: library.sizes(name) for name in self.library_functions()}
        n_p = max(len(tape.values), 1)
        self._step_call = _Call(library.cdll, "plant_step", self._sizes["plant_step"],
                                [self.nx, commands, 1, 1, n_p], [self.nx])  # fmt: skip
        inputs = [self.nx, commands, 1, n_p] if self.timed else [self.nx, commands, n_p]
        self._derivative_call = _Call(library.cdll, "plant_derivatives", self._sizes["plant_derivatives"], inputs,
                                      [self.nx])  # fmt: skip
        self._set_parameters()

    def library_functions(self) -> tuple[str, ...]:
        return FUNCTIONS

    def block_stepper(self):
        """``(plant_step call, the plant whose ``time`` is the start input and advances, or
        None: start 0)`` for the C loop driver (sim/block_loop.py); None when ``step`` does
        more than the call."""
        return self._step_call, (self if self.timed else None)

    def _set_parameters(self) -> None:
        for call in (self._step_call, self._derivative_call, *self._extra_calls()):
            call.inputs[-1][: self.parameters.size] = self.parameters

    def _extra_calls(self) -> list:
        return []

    def repack(self) -> None:
        """Read the parameters again (after a field of the plant was changed in place)."""
        tape = Tape(symbolic=False)
        self.read_parameters(tape)
        if tape.layout != self._layout:
            raise PlantBuildError(f"compiled plant {self.variant.name}: the change alters the topology "
                                  "(a number became zero or non-finite); build a new plant")  # fmt: skip
        self.parameters = np.array(tape.values, dtype=float)
        self._set_parameters()

    def _generate_source(self) -> str:
        tape = Tape(symbolic=True)
        self._sym = self.read_parameters(tape)
        if tape.layout != self._layout:
            raise PlantBuildError(f"compiled plant {self.variant.name}: the parameter layout depends on the mode "
                                  "(a defect of read_parameters)")  # fmt: skip
        functions = self.plant_functions(tape.vector())
        gen = ca.CodeGenerator("plant.c", {"casadi_int": "long long int", "casadi_real": "double"})
        for fn in functions:
            gen.add(fn)
        return gen.dump()


@dataclass
class CompiledArmPlant(CompiledMixin, ArmPlant):
    """``ArmPlant`` whose ``step`` and ``derivatives`` run as compiled C (same state layout)."""

    def __post_init__(self):
        super().__post_init__()
        self._attach(len(self.actuators))

    def state_size(self) -> int:
        return 2 * self.n + 4 * len(self.actuators)

    def state_layout(self) -> str:
        return f"[q, dq, (p_a, p_b, spool, spool_rate) x {len(self.actuators)}]"

    # -- parameters and topology --------------------------------------------------------
    def read_parameters(self, tape: Tape) -> dict:
        """Every number the symbolic model uses, through ``tape``."""
        o = self.options
        names = ("stribeck_ratio", "stribeck_velocity", "friction_smoothing", "end_stop_stiffness", "end_stop_damping")
        options = SimpleNamespace(**{name: tape(("options", name), getattr(o, name)) for name in names})
        actuators = []
        for k, (a, spec) in enumerate(zip(self.actuators, self.variant.actuators)):
            fields = {name: tape(("actuator", k, name), getattr(a, name)) for name in (
                "area_a", "area_b", "flow_area_a", "flow_area_b", "stroke", "dead_volume_a", "dead_volume_b",
                "bulk_modulus", "leakage", "valve_coefficient", "spool_omega", "spool_zeta", "coulomb",
                "viscous")}  # fmt: skip
            position = transmission(spec, _Scoped(tape, ("actuator", k)))
            position(tape.math.constant(0.0))  # its numbers are read on the tape now, in both modes
            actuators.append(SimpleNamespace(joint_index=a.joint_index, position=position, **fields))
        payload = None
        if self.payload_mount is not None:  # always parameters: set_payload changes them between periods
            point = [tape(("payload", "point", k), v, varies=True) for k, v in enumerate(self.payload_point)]
            payload = (self.payload_joint - 1, tape(("payload", "mass"), self.payload_mass, varies=True), point)
        return {
            "tree": TreeDynamics(self.model, tape, inertias=self._nominal_inertias, payload=payload),
            "supply": tape(("supply",), self.supply),
            "tank": tape(("tank",), self.tank),
            "options": options,
            "actuators": actuators,
            "passive": [(j, tape(("passive", j), damping)) for j, damping in self._passive_friction],
        }

    def topology(self) -> dict:
        """What the C depends on besides the parameter layout."""
        return {"plant": f"{type(self).__module__}.{type(self).__qualname__}", "n": self.n, "nx": self.nx,
                "substeps": self.options.substeps, "order": list(map(int, self._index)),
                "joints": TreeDynamics(self.model).topology(),
                "actuators": [(spec.kind, a.joint_index)
                              for a, spec in zip(self.actuators, self.variant.actuators)],
                **({"payload_joint": self.payload_joint} if self.payload_mount is not None else {})}  # fmt: skip

    def set_payload(self, mass_kg: float, offset_m=(0.0, 0.0, 0.0)) -> None:
        """``ArmPlant.set_payload``: the payload entries of the parameter vector change (no recompile)."""
        super().set_payload(mass_kg, offset_m)
        slots = self.__dict__.get("_payload_slots")
        if slots is None:
            entries = [path for path, kind in self._layout if kind == "p"]
            slots = self._payload_slots = [entries.index(("payload", "mass"))] + [
                entries.index(("payload", "point", k)) for k in range(3)]  # fmt: skip
        self.parameters[slots] = [self.payload_mass, *self.payload_point]
        self._set_parameters()

    # -- symbolic model ---------------------------------------------------------------
    def symbolic_base(self, time: ca.SX):
        """Base motion at ``time`` as ``TreeDynamics.rnea`` takes it; None: fixed base."""
        return None

    def symbolic_forward_dynamics(self, q, dq, tau, time):
        """Joint accelerations in the variant's joint order (Pinocchio's may differ: permuted)."""
        n, order = self.n, self._index
        q_p, dq_p, tau_p = ([None] * n for _ in range(3))
        for j, i in enumerate(order):
            q_p[i], dq_p[i], tau_p[i] = q[j], dq[j], tau[j]
        ddq_p = self._sym["tree"].forward_dynamics(ca.vertcat(*q_p), ca.vertcat(*dq_p), ca.vertcat(*tau_p),
                                                   self.symbolic_base(time))  # fmt: skip
        return ca.vertcat(*[ddq_p[i] for i in order])

    def symbolic_derivatives(self, state: ca.SX, command: ca.SX, time: ca.SX) -> ca.SX:
        n = self.n
        q, dq = state[:n], state[n : 2 * n]
        tau = [ca.SX(0)] * n
        rates = []
        for k, a in enumerate(self._sym["actuators"]):
            x, jac = a.position(q[a.joint_index])
            v = jac * dq[a.joint_index]
            force, d_hyd = self.symbolic_cylinder(k, state, command[k], x, v)
            tau[a.joint_index] = tau[a.joint_index] + jac * force
            rates += d_hyd
        for j, damping in self._sym["passive"]:
            tau[j] = tau[j] - damping * dq[j]
        return ca.vertcat(dq, self.symbolic_forward_dynamics(q, dq, tau, time), *rates)

    def symbolic_cylinder(self, k: int, state: ca.SX, command, x, v):
        """``ArmPlant.cylinder`` in CasADi: piston force and the four hydraulic rates."""
        a, o = self._sym["actuators"][k], self._sym["options"]
        supply, tank = self._sym["supply"], self._sym["tank"]
        base = 2 * self.n + 4 * k
        p_a, p_b, spool, spool_rate = (state[base + i] for i in range(4))
        q_a, q_b, spool_rate, spool_acc = symbolic_valve(command, spool, spool_rate, a.spool_omega, a.spool_zeta,
                                                         a.valve_coefficient, p_a, p_b, supply, tank)  # fmt: skip
        leak = a.leakage * (p_a - p_b)
        x_in = ca.fmin(ca.fmax(x, 0.0), a.stroke)
        volume_a = a.dead_volume_a + a.flow_area_a * x_in
        volume_b = a.dead_volume_b + a.flow_area_b * (a.stroke - x_in)
        dp_a = a.bulk_modulus / volume_a * (q_a - a.flow_area_a * v - leak)
        dp_b = a.bulk_modulus / volume_b * (q_b + a.flow_area_b * v + leak)
        stribeck = a.coulomb * (1 + (o.stribeck_ratio - 1) * ca.exp(-((v / o.stribeck_velocity) ** 2)))
        friction = stribeck * ca.tanh(v / o.friction_smoothing) + a.viscous * v
        stop = symbolic_end_stop(x, v, a.stroke, o)
        force = a.area_a * p_a - a.area_b * p_b - friction + stop
        return force, [dp_a, dp_b, spool_rate, spool_acc]

    def clamped(self, state: ca.SX) -> ca.SX:
        """The pressure clamp after every substep (``ArmPlant._clamp_pressures``)."""
        out = [state[i] for i in range(self.nx)]
        for k in range(len(self.actuators)):
            for j in (0, 1):
                i = 2 * self.n + 4 * k + j
                out[i] = ca.fmin(ca.fmax(out[i], 1.0e4), 1.2 * self._sym["supply"])
        return ca.vertcat(*out)

    def extra_functions(self, p: ca.SX) -> list[ca.Function]:
        """More functions for the same library (subclasses: e.g. the platform's twist)."""
        return []

    def plant_functions(self, p: ca.SX) -> list[ca.Function]:
        return rk4_functions(self, p, len(self.actuators), timed=self.timed) + self.extra_functions(p)

    # -- ArmPlant interface -----------------------------------------------------------
    def _checked(self, state, command) -> tuple[np.ndarray, np.ndarray]:
        state = np.ascontiguousarray(state, dtype=float)
        command = np.ascontiguousarray(command, dtype=float)
        if state.shape != (self.nx,):
            raise ValueError(f"compiled plant {self.variant.name}: state has shape {state.shape}, "
                             f"expected ({self.nx},) = {self.state_layout()}")  # fmt: skip
        if command.shape != (len(self.actuators),):
            raise ValueError(f"compiled plant {self.variant.name}: command has shape {command.shape}, expected "
                             f"({len(self.actuators)},), one valve command per actuator")  # fmt: skip
        return state, command

    def derivatives(self, state: np.ndarray, command: np.ndarray) -> np.ndarray:
        state, command = self._checked(state, command)
        return self._derivative_call(state, command, (self.time,)).copy()

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        """Advance one control period: ``substeps`` RK4 steps with pressure clamps, in C."""
        state, command = self._checked(state, command)
        start = self.time
        out = self._step_call(state, command, (float(period),), (start,)).copy()
        self.time = start + period
        return out


class _Scoped:
    """A tape whose paths are prefixed (an actuator's transmission numbers under its index)."""

    def __init__(self, tape: Tape, prefix: tuple):
        self._tape, self._prefix = tape, prefix
        self.symbolic, self.math = tape.symbolic, tape.math

    def __call__(self, path: tuple, value: float):
        return self._tape((*self._prefix, *path), value)


def rk4_functions(plant, p: ca.SX, commands: int, timed: bool) -> list[ca.Function]:
    """``plant_derivatives(state, command, [time,] p)`` and ``plant_step(state, command, period,
    start, p)``: ``substeps`` RK4 substeps with ``plant.clamped`` after each, stage times as in
    ``ArmPlant.step`` (for plants with prescribed motion)."""
    x, u, t = ca.SX.sym("state", plant.nx), ca.SX.sym("command", commands), ca.SX.sym("time")
    inputs, names = [x, u, t, p], ["state", "command", "time", "p"]
    if not timed:
        inputs, names = [x, u, p], ["state", "command", "p"]
    f = ca.Function("plant_derivatives", inputs, [plant.symbolic_derivatives(x, u, t)], names, ["rate"],
                    {"cse": True})  # fmt: skip

    def rate(state, stage):
        return f(state, u, stage, p) if timed else f(state, u, p)

    # one RK4 substep + clamp as an SX function; the period calls it `substeps` times
    # (codegen emits it once: the C stays the size of one substep)
    h = ca.SX.sym("h")
    k1 = rate(x, t)
    k2 = rate(x + 0.5 * h * k1, t + 0.5 * h)
    k3 = rate(x + 0.5 * h * k2, t + 0.5 * h)
    k4 = rate(x + h * k3, t + h)
    substep = ca.Function("plant_substep", [x, u, h, t, p], [plant.clamped(x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4))],
                          {"cse": True})  # fmt: skip
    xm, um, pm = ca.MX.sym("state", plant.nx), ca.MX.sym("command", commands), ca.MX.sym("p", p.shape[0])
    period, start = ca.MX.sym("period"), ca.MX.sym("start")
    state, hm = xm, period / plant.options.substeps
    for i in range(plant.options.substeps):
        state = substep(state, um, hm, start + i * hm, pm)
    step = ca.Function("plant_step", [xm, um, period, start, pm], [state], ["state", "command", "period", "start", "p"],
                       ["next_state"])  # fmt: skip
    return [f, step]


class _Call:
    """A CasADi-generated C function with statically reserved argument and work buffers."""

    def __init__(self, lib: ctypes.CDLL, name: str, sizes, inputs: list[int], outputs: list[int]):
        sz_arg, sz_res, sz_iw, sz_w = sizes
        self.fn = getattr(lib, name)
        self.fn.restype = ctypes.c_int
        self.inputs = [np.zeros(k) for k in inputs]
        self.outputs = [np.zeros(k) for k in outputs]
        self.arg = (ctypes.c_void_p * max(sz_arg, len(inputs)))(*[b.ctypes.data for b in self.inputs])
        self.res = (ctypes.c_void_p * max(sz_res, len(outputs)))(*[b.ctypes.data for b in self.outputs])
        self.iw = (ctypes.c_longlong * max(sz_iw, 1))()
        self.w = (ctypes.c_double * max(sz_w, 1))()
        self.fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        self._args = (self.arg, self.res, self.iw, self.w, 0)
        self.name = name

    def __call__(self, *values) -> np.ndarray:
        for buffer, value in zip(self.inputs, values):
            buffer[:] = value
        if self.fn(*self._args) != 0:
            raise RuntimeError(f"compiled plant: {self.name} returned an error")
        return self.outputs[0]


# plant model -> (Python class, compiled class) as "module:Class", and what "auto" picks:
# compiled for every model. The Python classes are the reference the compiled ones are
# tested against (tests/test_compiled_plant.py) and what --plant python runs.
PLANTS = {
    "arm": ("vdc_compose.sim.plant:ArmPlant", "vdc_compose.sim.compiled_plant:CompiledArmPlant", "compiled"),
    "platform": ("vdc_compose.sim.platform:PlatformArmPlant",
                 "vdc_compose.sim.compiled_platform:CompiledPlatformArmPlant", "compiled"),
    "gear_backlash": ("vdc_compose.sim.gear_backlash:GearBacklashPlant",
                      "vdc_compose.sim.compiled_gear_backlash:CompiledGearBacklashPlant", "compiled"),
    "hsea": ("vdc_compose.sim.hsea_plant:HseaPlant", "vdc_compose.sim.compiled_hsea:CompiledHseaPlant", "compiled"),
}  # fmt: skip
PLANT_KINDS = ("auto", "compiled", "python")


def _load(path: str):
    import importlib

    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def make_arm_plant(variant, options=None, kind: str = "compiled", model: str = "arm", **fields):
    """The plant ``model`` ("arm", "platform" with ``motion=``, "gear_backlash", "hsea" with
    ``HseaPlantOptions``), compiled when ``kind`` is "compiled" or "auto", in Python when it is
    "python". A compiled plant that cannot be built raises ``PlantBuildError`` naming
    ``--plant python``; there is no silent fallback."""
    if kind not in PLANT_KINDS:
        raise ValueError(f"plant kind must be one of {', '.join(PLANT_KINDS)}, not '{kind}'")
    if model not in PLANTS:
        raise ValueError(f"unknown plant model '{model}'; known: {', '.join(PLANTS)}")
    if options is None:
        if model == "hsea":
            from vdc_compose.sim.hsea_plant import HseaPlantOptions as Options
        else:
            from vdc_compose.sim.plant import PlantOptions as Options
        options = Options()
    if kind == "auto":
        kind = PLANTS[model][2]
    python, compiled = (_load(path) for path in PLANTS[model][:2])
    if kind == "python":
        return python(variant, options, **fields)
    try:
        return compiled(variant, options, **fields)
    except NotImplementedError as error:
        message = f"{variant.name}: {error}; simulate with --plant python (the Python reference plant)"
        raise PlantBuildError(message) from None


# -- benchmark --------------------------------------------------------------------------
def _excitation(t: float, m: int) -> np.ndarray:
    base = np.array([0.3 * math.sin(2 * math.pi * t), 0.2 * math.sin(3 * t), -0.2 * math.sin(5 * t),
                     0.2 * math.sin(4 * t)])  # fmt: skip
    return np.resize(base, m)


def bench(variant_path: Path, seconds: float = 1.0) -> dict:
    """Open-loop valve excitation with both plants, one after the other in this run:
    simulated seconds per wall second, and the compiled plant's build time."""
    from vdc_compose.variant import load_variant

    variant = load_variant(variant_path)
    motion = None
    if kind_of(variant.base).moving_base:
        from vdc_compose.sim.platform import PlatformMotion

        motion = PlatformMotion()  # the floating_base_waves platform
    model, fields, options = ("arm", {}, None) if motion is None else ("platform", {"motion": motion}, None)
    if any(getattr(a, "backlash", None) is not None for a in variant.actuators):
        from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS
        from vdc_compose.sim.plant import PlantOptions

        model, options = "gear_backlash", PlantOptions(substeps=BACKLASH_SUBSTEPS)  # as the backlash scenarios
    compiled = make_arm_plant(variant, options, kind="compiled", model=model, **fields)
    if not isinstance(compiled, CompiledArmPlant):
        raise NotImplementedError(f"{variant.name}: no compiled plant for this variant")
    python = make_arm_plant(variant, options, kind="python", model=model, **fields)
    q0 = np.zeros(python.n)
    q0[:3] = [0.0, 0.3, -1.2]  # slew, lift, tilt of the arm scenarios
    q0 = np.clip(q0, [link.joint.limits.lower for link in variant.links],
                 [link.joint.limits.upper for link in variant.links])  # fmt: skip
    figures = {"build_s": compiled.build_seconds, "compiled_now": float(compiled.compiled_now), "model": model}
    for name, plant, duration in (("python", python, min(seconds, 0.3)), ("compiled", compiled, seconds)):
        state = plant.initial_state(q0)
        steps = int(round(duration * 1000))
        start = time.perf_counter()
        for k in range(steps):
            state = plant.step(state, _excitation(k * 1e-3, len(plant.actuators)), 1e-3)
        figures[f"{name}_realtime"] = duration / (time.perf_counter() - start)
    figures["speedup"] = figures["compiled_realtime"] / figures["python_realtime"]
    return figures


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m vdc_compose.sim.compiled_plant",
                                     description=__doc__.split("\n")[0])  # fmt: skip
    parser.add_argument("--bench", type=Path, required=True, metavar="VARIANT.yaml")
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds for the compiled plant")
    args = parser.parse_args(argv)
    from vdc_compose.sim import compiled_plant  # not __main__: one class identity with compiled_platform

    f = compiled_plant.bench(args.bench, args.seconds)
    build = "compiled" if f["compiled_now"] else "cache hit"
    print(f"{args.bench.stem} ({f['model']} plant): build {f['build_s']:.2f} s ({build})")
    print(f"  python   plant: {f['python_realtime']:8.2f} simulated s per wall s")
    print(f"  compiled plant: {f['compiled_realtime']:8.2f} simulated s per wall s  ({f['speedup']:.0f}x)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
