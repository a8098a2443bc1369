"""The plant compiled: one control period (every RK4 substep and pressure clamp) as one
CasADi function, generated to C, built with the system compiler and called through ctypes.

Same equations as ``ArmPlant`` (sim/plant.py): the hydraulics of ``ArmPlant.cylinder``
written with ``if_else`` (spool saturation, orifice branches, end stops), the three
transmissions in symbolic form, passive-joint viscous friction, and rigid-body forward
dynamics derived in ``sim/forward_dynamics.py`` (RNEA + mass matrix + Cholesky, checked
against Pinocchio's ABA). The library is cached by the hash of its C source under
``VDC_COMPOSE_CACHE``, like the controllers (runtime/build.py).

Benchmark, both plants side by side in one run:
    python -m vdc_compose.sim.compiled_plant --bench variants/hiab033_arm.yaml
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from vdc_compose.kinds.protocol import CASADI_MATH
from vdc_compose.kinds.registry import kind_of
from vdc_compose.runtime.build import CompileError, cached_library, compiler
from vdc_compose.sim.forward_dynamics import TreeDynamics
from vdc_compose.sim.plant import ArmPlant

log = logging.getLogger(__name__)

COMPILE_FLAGS = ("-O2", "-fPIC", "-shared")
_LIBRARIES: dict[Path, ctypes.CDLL] = {}  # loaded once per process


def transmission(actuator):
    """Symbolic ``q -> (x, dx/dq)`` of ``actuator``: its kind's plant part, in CasADi."""
    plant = _plant_part(actuator)
    if plant is None:
        raise NotImplementedError(
            f"compiled plant: no symbolic transmission for actuator '{actuator.name}' of kind "
            f"'{actuator.kind}'; use the Python plant (ArmPlant) for this variant"
        )
    return plant(actuator, CASADI_MATH).position


def _plant_part(actuator):
    """The plant part of the actuator's registered kind; None for an unregistered one."""
    try:
        return kind_of(actuator).plant
    except LookupError:
        return None


def _root(dp):
    return ca.sign(dp) * ca.sqrt(ca.fabs(dp))


@dataclass
class CompiledArmPlant(ArmPlant):
    """``ArmPlant`` whose ``step`` and ``derivatives`` run as compiled C (same state layout)."""

    def __post_init__(self):
        super().__post_init__()
        self._transmissions = [transmission(a) for a in self.variant.actuators]
        self.nx = self.state_size()
        start = time.perf_counter()
        source = self._generate_source()
        self.library_path, self.compiled_now = _build(source, self.variant.name)
        self.build_seconds = time.perf_counter() - start  # codegen + compile (or cache hit)
        lib = _LIBRARIES.get(self.library_path)
        if lib is None:
            lib = _LIBRARIES[self.library_path] = ctypes.CDLL(str(self.library_path))
        self._library = lib
        m = len(self.actuators)
        self._step_call = _Call(lib, "plant_step", self._sizes["plant_step"], [self.nx, m, 1, 1], [self.nx])
        self._derivative_call = _Call(lib, "plant_derivatives", self._sizes["plant_derivatives"], [self.nx, m, 1],
                                      [self.nx])  # fmt: skip

    def state_size(self) -> int:
        return 2 * self.n + 4 * len(self.actuators)

    def state_layout(self) -> str:
        return f"[q, dq, (p_a, p_b, spool, spool_rate) x {len(self.actuators)}]"

    # -- symbolic model ---------------------------------------------------------------
    def symbolic_base(self, time: ca.SX):
        """Base motion at ``time`` as ``TreeDynamics.rnea`` takes it; None: fixed base."""
        return None

    def symbolic_derivatives(self, state: ca.SX, command: ca.SX, time: ca.SX) -> ca.SX:
        n = self.n
        q, dq = state[:n], state[n : 2 * n]
        tau = [ca.SX(0)] * n
        rates = []
        for k, a in enumerate(self.actuators):
            x, jac = self._transmissions[k](q[a.joint_index])
            v = jac * dq[a.joint_index]
            force, d_hyd = self.symbolic_cylinder(k, state, command[k], x, v)
            tau[a.joint_index] = tau[a.joint_index] + jac * force
            rates += d_hyd
        for j, damping in self._passive_friction:
            tau[j] = tau[j] - damping * dq[j]
        # Pinocchio's joint order may differ from the variant's: permute in and out
        order = self._index
        q_p, dq_p, tau_p = ([None] * n for _ in range(3))
        for j, i in enumerate(order):
            q_p[i], dq_p[i], tau_p[i] = q[j], dq[j], tau[j]
        ddq_p = TreeDynamics(self.model).forward_dynamics(ca.vertcat(*q_p), ca.vertcat(*dq_p), ca.vertcat(*tau_p),
                                                          self.symbolic_base(time))  # fmt: skip
        ddq = ca.vertcat(*[ddq_p[i] for i in order])
        return ca.vertcat(dq, ddq, *rates)

    def symbolic_cylinder(self, k: int, state: ca.SX, command, x, v):
        """``ArmPlant.cylinder`` in CasADi: piston force and the four hydraulic rates."""
        a, o = self.actuators[k], self.options
        base = 2 * self.n + 4 * k
        p_a, p_b, spool, spool_rate = (state[base + i] for i in range(4))
        spool_acc = a.spool_omega**2 * (command - spool) - 2 * a.spool_zeta * a.spool_omega * spool_rate
        held = ca.logic_or(ca.logic_and(spool >= 1, spool_acc > 0), ca.logic_and(spool <= -1, spool_acc < 0))
        spool_acc = ca.if_else(held, 0.0, spool_acc)
        spool_rate = ca.if_else(held, 0.0, spool_rate)
        u = ca.fmin(ca.fmax(spool, -1.0), 1.0)
        c = a.valve_coefficient
        opening = u >= 0
        q_a = ca.if_else(opening, c * u * _root(self.supply - p_a), c * u * _root(p_a - self.tank))
        q_b = ca.if_else(opening, -c * u * _root(p_b - self.tank), -c * u * _root(self.supply - p_b))
        leak = a.leakage * (p_a - p_b)
        x_in = ca.fmin(ca.fmax(x, 0.0), a.stroke)
        volume_a = a.dead_volume_a + a.flow_area_a * x_in
        volume_b = a.dead_volume_b + a.flow_area_b * (a.stroke - x_in)
        dp_a = a.bulk_modulus / volume_a * (q_a - a.flow_area_a * v - leak)
        dp_b = a.bulk_modulus / volume_b * (q_b + a.flow_area_b * v + leak)
        stribeck = a.coulomb * (1 + (o.stribeck_ratio - 1) * ca.exp(-((v / o.stribeck_velocity) ** 2)))
        friction = stribeck * ca.tanh(v / o.friction_smoothing) + a.viscous * v
        stop = ca.if_else(
            x < 0,
            o.end_stop_stiffness * (-x) - o.end_stop_damping * ca.fmin(v, 0.0),
            ca.if_else(x > a.stroke, -o.end_stop_stiffness * (x - a.stroke) - o.end_stop_damping * ca.fmax(v, 0.0),
                       0.0),
        )  # fmt: skip
        force = a.area_a * p_a - a.area_b * p_b - friction + stop
        return force, [dp_a, dp_b, spool_rate, spool_acc]

    def _clamped(self, state: ca.SX) -> ca.SX:
        out = [state[i] for i in range(self.nx)]
        for k in range(len(self.actuators)):
            for j in (0, 1):
                i = 2 * self.n + 4 * k + j
                out[i] = ca.fmin(ca.fmax(out[i], 1.0e4), 1.2 * self.supply)
        return ca.vertcat(*out)

    def extra_functions(self) -> list[ca.Function]:
        """More functions for the same library (subclasses: e.g. the platform's twist)."""
        return []

    def _functions(self) -> list[ca.Function]:
        x, u, t = ca.SX.sym("state", self.nx), ca.SX.sym("command", len(self.actuators)), ca.SX.sym("time")
        f = ca.Function("plant_derivatives", [x, u, t], [self.symbolic_derivatives(x, u, t)],
                        ["state", "command", "time"], ["rate"], {"cse": True})  # fmt: skip
        # one RK4 substep + clamp as an SX function; the period calls it `substeps` times
        # (codegen emits it once: the C stays the size of one substep). Stage times as in
        # ArmPlant.step, for plants with prescribed motion.
        h = ca.SX.sym("h")
        k1 = f(x, u, t)
        k2 = f(x + 0.5 * h * k1, u, t + 0.5 * h)
        k3 = f(x + 0.5 * h * k2, u, t + 0.5 * h)
        k4 = f(x + h * k3, u, t + h)
        substep = ca.Function("plant_substep", [x, u, h, t],
                              [self._clamped(x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4))], {"cse": True})  # fmt: skip
        xm, um = ca.MX.sym("state", self.nx), ca.MX.sym("command", len(self.actuators))
        pm, start = ca.MX.sym("period"), ca.MX.sym("start")
        state, hm = xm, pm / self.options.substeps
        for i in range(self.options.substeps):
            state = substep(state, um, hm, start + i * hm)
        step = ca.Function("plant_step", [xm, um, pm, start], [state], ["state", "command", "period", "start"],
                           ["next_state"])  # fmt: skip
        return [f, step, *self.extra_functions()]

    def _generate_source(self) -> str:
        functions = self._functions()
        self._sizes = {fn.name(): (fn.sz_arg(), fn.sz_res(), fn.sz_iw(), fn.sz_w()) for fn in functions}
        gen = ca.CodeGenerator("plant.c", {"casadi_int": "long long int", "casadi_real": "double"})
        for fn in functions:
            gen.add(fn)
        return gen.dump()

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
        return self._derivative_call(state, command, np.array([self.time])).copy()

    def step(self, state: np.ndarray, command: np.ndarray, period: float) -> np.ndarray:
        """Advance one control period: ``substeps`` RK4 steps with pressure clamps, in C."""
        state, command = self._checked(state, command)
        start = self.time
        out = self._step_call(state, command, np.array([float(period)]), np.array([start])).copy()
        self.time = start + period
        return out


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
        self.name = name

    def __call__(self, *values: np.ndarray) -> np.ndarray:
        for buffer, value in zip(self.inputs, values):
            buffer[:] = value
        if self.fn(self.arg, self.res, self.iw, self.w, 0) != 0:
            raise RuntimeError(f"compiled plant: {self.name} returned an error")
        return self.outputs[0]


def _build(source: str, stem: str) -> tuple[Path, bool]:
    """Compile ``source`` to a shared library cached by the hash of source, compiler and
    flags; returns the path to load and whether it was compiled now (False: cache hit)."""
    cc = compiler()
    digest = hashlib.sha256()
    digest.update(cc.encode())
    digest.update(" ".join(COMPILE_FLAGS).encode())
    digest.update(source.encode())

    def build(out: Path) -> None:
        c_file = out.with_name("plant.c")
        c_file.write_text(source)
        result = subprocess.run([cc, *COMPILE_FLAGS, str(c_file), "-o", str(out), "-lm"], capture_output=True,
                                text=True)  # fmt: skip
        if result.returncode != 0:
            raise CompileError(f"compiling the plant of {stem} failed:\n{result.stderr.strip()}")

    return cached_library("plants", f"{stem}-plant-{digest.hexdigest()[:24]}.so", build)


# plant model -> (Python class, compiled class) as "module:Class", and what "auto" picks:
# compiled where the golden traces pass with it unchanged (arm_tracking and
# floating_base_waves give byte-identical traces), Python for the gear gap: there a
# rounding-level difference crosses an encoder count at 7.49 s of backlash_3s and the
# hunting limit cycle in the gap grows it to 3.4e-4 rad, beyond the golden Q_ATOL.
PLANTS = {
    "arm": ("vdc_compose.sim.plant:ArmPlant", "vdc_compose.sim.compiled_plant:CompiledArmPlant", "compiled"),
    "platform": ("vdc_compose.sim.platform:PlatformArmPlant",
                 "vdc_compose.sim.compiled_platform:CompiledPlatformArmPlant", "compiled"),
    "gear_backlash": ("vdc_compose.sim.gear_backlash:GearBacklashPlant",
                      "vdc_compose.sim.compiled_gear_backlash:CompiledGearBacklashPlant", "python"),
    "hsea": ("vdc_compose.sim.hsea_plant:HseaPlant", "vdc_compose.sim.hsea_plant:HseaPlant", "python"),  # Python only
}  # fmt: skip
PLANT_KINDS = ("auto", "compiled", "python")


def _load(path: str):
    import importlib

    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def make_arm_plant(variant, options=None, kind: str = "compiled", model: str = "arm", **fields) -> ArmPlant:
    """The plant ``model`` ("arm", "platform" with ``motion=``, "gear_backlash"), compiled
    when ``kind`` is "compiled" (or "auto" and ``PLANTS`` says so) and the variant can be
    compiled, else in Python: a variant with an actuator kind the compiled plant does not
    know falls back to the Python plant, and so does a machine without a C compiler (with
    a note on stderr)."""
    from vdc_compose.sim.plant import PlantOptions

    options = options or PlantOptions()
    if kind not in PLANT_KINDS:
        raise ValueError(f"plant kind must be one of {', '.join(PLANT_KINDS)}, not '{kind}'")
    if model not in PLANTS:
        raise ValueError(f"unknown plant model '{model}'; known: {', '.join(PLANTS)}")
    if kind == "auto":
        kind = PLANTS[model][2]
    python, compiled = (_load(path) for path in PLANTS[model][:2])
    if kind == "python":
        return python(variant, options, **fields)
    try:
        return compiled(variant, options, **fields)
    except (NotImplementedError, CompileError) as error:
        log.warning("%s; falling back to the Python plant", error)
        return python(variant, options, **fields)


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
