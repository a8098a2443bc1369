"""Scenarios still written in Python (the gear backlash and the HSEA contact experiments):
the generated VDC controller and a baseline side by side on one plant. Every other
scenario is a file under scenarios/ (vdc_compose/scenario, sim/scenario_run.py).

Each scenario returns named runs (traces) and metrics ``{name: value}`` as documented in
the README. Metrics compare runs of the same reference on the same plant.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vdc_compose.sim.closed_loop import Trace, VdcLoopController, run
from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS
from vdc_compose.sim.plant import PlantOptions
from vdc_compose.sim.plant_choice import PLANT_KIND, arm_plant
from vdc_compose.sim.result import ScenarioResult
from vdc_compose.sim.trajectories import PointToPoint
from vdc_compose.variant.format import Variant

__all__ = ["PLANT_KIND", "SCENARIOS", "ScenarioResult", "arm_plant"]


@dataclass(frozen=True)
class Scenario:
    name: str
    variant: str  # the variant it is written for
    description: str
    run: Callable[..., ScenarioResult]
    # Further controllers the scenario compares against: name -> the variant to compose from
    # the scenario's own; ``pipeline.run_scenario`` composes them and passes ``companions``.
    companions: Mapping[str, Callable[[Variant], Variant]] = field(default_factory=dict)


def rmse_deg(trace: Trace) -> np.ndarray:
    error = trace.q_d - trace.q
    return np.degrees(np.sqrt(np.mean(error**2, axis=0)))


def _vdc(generated: Path, variant: Variant, adapt: bool, real: str = "double"):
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


SCENARIOS: dict[str, Scenario] = {}


# -- backlash (P-II section 7) --------------------------------------------------------

BACKLASH_HOLD = 2.0  # s at each waypoint after its ramp
BACKLASH_WINDOW = 1.0  # s: the steady-state window is the last second of every hold
THETA_BC = ("inverse_slope", "right_offset", "left_offset")  # [1/m, c_r, c_l]


BACKLASH_CYCLE = (10.0, 0.0, -10.0, 0.0)  # deg, slew waypoints of one cycle (P-II Fig. 5)


def backlash_reference(ramp: float, cycles: int, hold: float = BACKLASH_HOLD, start: float = 0.5,
                       cycle: tuple[float, ...] = BACKLASH_CYCLE):  # fmt: skip
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg (quintic ramps of ``ramp`` s, each followed by a
    ``hold``), ``cycles`` times; lift and tilt held. Returns the reference, its duration,
    the steady-state windows ``(t0, t1)`` (the last ``BACKLASH_WINDOW`` of every hold) and q0."""
    q0 = np.array([0.0, 0.3, -1.2])
    slew = [0.0] + [math.radians(d) for _ in range(cycles) for d in cycle]
    points = [np.array([s, q0[1], q0[2]]) for s in slew]
    times, windows, t = [], [], start
    for _ in slew[1:]:
        times.append((t, t + ramp))
        t += ramp + hold
        windows.append((t - min(BACKLASH_WINDOW, hold), t))
    return PointToPoint.through(points, times), t, windows, q0


def _backlash_off(loop: VdcLoopController) -> VdcLoopController:
    """Baseline: the same generated controller with the backlash inverse switched off:
    theta_bc fixed at [1, 0, 0] (no adaptation) and no jump gain c_k, which reduces the
    law to ``qdot_r = qdot_d + lambda (q_d - q)`` away from ``qdot_d = 0`` (test_backlash.py)."""
    c = loop.controller
    c.set_param("references.backlash_slew", [1.0, 0.0, 0.0])
    c.set_param("references.backlash_slew_adapt", 0.0)
    switch = c.get_param("references.backlash_slew_switch")
    switch[3] = 0.0
    c.set_param("references.backlash_slew_switch", switch)
    if c.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    return loop


def backlash_cycles(generated: Path, variant: Variant, ramp: float, name: str, cycles: int = 4,
                    progress=None, options: PlantOptions | None = None, hold: float = BACKLASH_HOLD,
                    cycle: tuple[float, ...] = BACKLASH_CYCLE) -> ScenarioResult:  # fmt: skip
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg, four cycles, on a plant with a true gear gap;
    VDC with the adaptive backlash inverse vs the same controller with it switched off."""
    options = options or PlantOptions(substeps=BACKLASH_SUBSTEPS)
    reference, duration, windows, q0 = backlash_reference(ramp, cycles, hold, cycle=cycle)
    joint = next(a.joint for a in variant.actuators if getattr(a, "backlash", None) is not None)
    j = [link.joint.name for link in variant.links].index(joint)
    group = f"theta_hat.backlash_{joint}"
    result = ScenarioResult(name, variant.name)
    loops = {"compensated": _vdc(generated, variant, adapt=False),
             "baseline": _backlash_off(_vdc(generated, variant, adapt=False))}  # fmt: skip
    for i, (run_name, loop) in enumerate(loops.items()):
        estimates = []

        def controller(*signals, loop=loop, estimates=estimates):
            command = loop(*signals)
            estimates.append([loop.last_outputs[f"{group}.{p}"] for p in THETA_BC])
            return command

        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(loops) * duration))

        plant = arm_plant(variant, options, "gear_backlash", deflections=[])
        trace = run(plant, controller, reference, duration, q0, seed=1 + i, progress=report)
        result.runs[run_name] = trace
        # deflection after each period, aligned with the trace's samples (taken before the period)
        deflection = np.concatenate([[0.0], np.array(plant.deflections)[:-1, 0]])
        result.series.setdefault("gear_deflection", ("rack minus joint angle, theta_m - q [mrad]", {
            "gap edge +b/2": (trace.time, np.full(trace.time.size, 500 * options.backlash_true)),
            "gap edge -b/2": (trace.time, np.full(trace.time.size, -500 * options.backlash_true))}))[1][run_name] = (
            trace.time, 1e3 * deflection)  # fmt: skip
        estimates = np.array(estimates)
        error = np.degrees(np.abs(trace.q_d[:, j] - trace.q[:, j]))
        held = [error[(trace.time >= t0) & (trace.time < t1)].mean() for t0, t1 in windows]
        result.metrics[f"steady_state_error_deg.{run_name}"] = float(np.mean(held))
        result.metrics[f"steady_state_error_deg_last_cycle.{run_name}"] = float(np.mean(held[-len(cycle) :]))
        result.metrics[f"steady_state_error_max_deg.{run_name}"] = float(np.max(held))
        result.metrics[f"rmse_deg.{run_name}.{joint}"] = float(rmse_deg(trace)[j])
        if run_name == "compensated":
            for k, p in enumerate(THETA_BC):
                result.metrics[f"theta_bc_final.{p}"] = float(estimates[-1, k])
            result.series["theta_bc"] = ("adapted backlash offsets c_r, c_l [mrad]", {
                "c_r": (trace.time, 1e3 * estimates[:, 1]), "c_l": (trace.time, 1e3 * estimates[:, 2])})  # fmt: skip
    result.metrics["backlash_true"] = options.backlash_true
    result.metrics["ratio.compensated_over_baseline"] = (
        result.metrics["steady_state_error_deg.compensated"] / result.metrics["steady_state_error_deg.baseline"]
    )
    return result


def backlash_6s(generated: Path, variant: Variant, progress=None) -> ScenarioResult:
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg, 6 s ramps, four cycles, true gear gap;
    adaptive backlash inverse vs none."""
    return backlash_cycles(generated, variant, 6.0, "backlash_6s", progress=progress)


def backlash_3s(generated: Path, variant: Variant, progress=None) -> ScenarioResult:
    """Slew 0 -> 10 -> 0 -> -10 -> 0 deg, 3 s ramps, four cycles, true gear gap;
    adaptive backlash inverse vs none."""
    return backlash_cycles(generated, variant, 3.0, "backlash_3s", progress=progress)


for _scenario in (backlash_6s, backlash_3s):
    SCENARIOS[_scenario.__name__] = Scenario(
        _scenario.__name__, "hiab033_backlash", _scenario.__doc__.split("\n")[0], _scenario
    )


# -- hydraulic series elastic actuator (P-V, P-VI): contact with stiff and soft obstacles --------


HSEA_START, HSEA_GOAL = 0.10, 0.32  # m; the obstacle is at 0.30 m (hsea_plant.STIFF, SOFT)
HSEA_MOVES = ((0.5, 4.5), (8.0, 12.0))  # quintic out (into the obstacle), hold, back
HSEA_DURATION = 13.0
HSEA_HOLD = (7.0, 8.0)  # s, window of the static metrics (the end of the hold)


def _hsea_controller(generated: Path, **params):
    from vdc_compose import Controller

    controller = Controller(generated)
    for name, value in params.items():
        controller.set_param(name, value)
    if controller.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    return controller


def linear_companion(variant: Variant) -> Variant:
    """The same rig with ``controller: linear`` (the P-V design), composed by the pipeline."""
    return variant.model_copy(update={"controller": "linear", "name": f"{variant.name}_linear"})


HSEA_FILTER_HZ = 24.0  # rate filters of the HSEA sensors (second order)


def hsea_run(plant, controller, reference, duration: float, seed: int = 1, progress=None,
             filter_hz: float | None = None):
    """Close the 1 kHz loop around a generated HSEA controller; returns the trace and the
    true contact force, spring compression and estimated contact force per tick."""
    from vdc_compose.sim.sensors import SensorModel, SensorOptions

    actuator, joint = plant.actuator.name, plant.actuator.joint
    period = 1.0 / plant.variant.control.rate_hz
    x0 = reference(0.0)[0][0]
    state = plant.initial_state(x0)
    # Heidenhain load encoder and MTS compression sensor: 1 um; 24 Hz filters on the rates.
    options = SensorOptions(prismatic_resolution=1e-6, filter_hz=filter_hz or HSEA_FILTER_HZ)
    sensors = SensorModel(["prismatic", "prismatic"], 1, period, options, seed, [x0, 0.0], state[4:6])
    out = {key: [] for key in ("t", "q", "q_d", "u", "p", "status", "f_env", "x_sp", "f_e")}
    for k in range(int(round(duration / period))):
        t = k * period
        x_d, dx_d, ddx_d = reference(t)
        x_sp = plant.compression(state)
        positions, rates, pressures = sensors.measure(np.array([state[0], x_sp]),
                                                      np.array([state[1], state[3] - state[1]]), state[4:6])
        signals = {f"q.{joint}": positions[0], f"dq.{joint}": rates[0], f"x_sp.{actuator}": positions[1],
                   f"dx_sp.{actuator}": rates[1], f"p_a.{actuator}": pressures[0], f"p_b.{actuator}": pressures[1],
                   "p_s": plant.supply, "p_t": plant.tank}  # fmt: skip
        result = controller.step(signals, {f"q_d.{joint}": x_d[0], f"dq_d.{joint}": dx_d[0],
                                           f"ddq_d.{joint}": ddx_d[0]})  # fmt: skip
        command = result[f"u.{actuator}"]
        out["t"].append(t)
        out["q"].append([state[0]])
        out["q_d"].append([x_d[0]])
        out["u"].append([command])
        out["p"].append(state[4:6].copy())
        out["status"].append(result["status"])
        out["f_env"].append(plant.options.contact.force(state[0], state[1]))
        out["x_sp"].append(x_sp)
        out["f_e"].append(result[f"f_e.{joint}"])
        state = plant.step(state, command, period)
        if not np.all(np.isfinite(state)):
            raise FloatingPointError(f"the plant state became non-finite at t = {t:.3f} s")
        if progress is not None and k % 100 == 0:
            progress(t)
    trace = Trace(np.array(out["t"]), np.array(out["q"]), np.array(out["q_d"]), np.array(out["u"]),
                  np.array(out["p"]), np.array(out["status"]), [joint], [actuator], (joint,))  # fmt: skip
    return trace, {key: np.array(out[key]) for key in ("f_env", "x_sp", "f_e")}


def hsea_contact(generated: Path, variant: Variant, contact, progress=None, duration: float = HSEA_DURATION,
                 runs: tuple[str, ...] = ("impedance", "baseline", "linear"),
                 companions: Mapping[str, Path] | None = None) -> ScenarioResult:  # fmt: skip
    """Quintic load move 0.10 -> 0.32 m into an obstacle at 0.30 m, hold, back (P-VI Figs. 5-9);
    VDC + impedance vs VDC without it (D_d = 0) vs the P-V linear controller with PBIC
    (``companions["linear"]``: its generated folder, see ``pipeline.run_scenario``)."""
    from vdc_compose.sim.hsea_plant import HseaPlantOptions

    companions = companions or {}
    if "linear" in runs and "linear" not in companions:
        raise ValueError("the 'linear' run needs the composed linear controller: run the scenario through "
                         "pipeline.run_scenario, or pass companions={'linear': folder}")  # fmt: skip

    joint = variant.actuators[0].joint
    reference = PointToPoint.through([[HSEA_START], [HSEA_GOAL], [HSEA_START]], list(HSEA_MOVES))
    makers = {
        "impedance": lambda: _hsea_controller(generated),
        "baseline": lambda: _hsea_controller(generated, **{f"references.impedance_{joint}": 0.0}),
        "linear": lambda: _hsea_controller(companions["linear"]),
    }
    result = ScenarioResult("", variant.name)
    for i, name in enumerate(runs):
        plant = arm_plant(variant, HseaPlantOptions(contact=contact), "hsea")

        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(runs) * duration))

        trace, extra = hsea_run(plant, makers[name](), reference, duration, seed=1 + i, progress=report)
        result.runs[name] = trace
        time, error = trace.time, (trace.q_d - trace.q)[:, 0]
        touching = np.flatnonzero(extra["f_env"] > 0)
        before = time < (time[touching[0]] if touching.size else HSEA_MOVES[0][1])
        # the return, once the reference is back in free space (left of the obstacle) and the load off it
        after = (time > (time[touching[-1]] if touching.size else HSEA_MOVES[1][0])) & (time > HSEA_MOVES[1][0])
        after &= (trace.q_d[:, 0] < contact.position) & (time <= HSEA_MOVES[1][1] + 0.5)
        hold = (time >= HSEA_HOLD[0]) & (time < HSEA_HOLD[1])
        m = result.metrics
        m[f"peak_contact_force_n.{name}"] = float(extra["f_env"].max())
        m[f"static_contact_force_n.{name}"] = float(extra["f_env"][hold].mean())
        m[f"free_space_error_mm.{name}.positive"] = float(1e3 * np.abs(error[before]).max())
        m[f"free_space_error_mm.{name}.negative"] = float(1e3 * np.abs(error[after]).max()) if after.any() else math.nan
        m[f"static_error_mm.{name}"] = float(1e3 * error[hold].mean())
        m[f"force_estimate_error_n.{name}"] = float(np.abs(extra["f_e"][hold] - extra["f_env"][hold]).mean())
        for stem, label, values in (("contact_force", "contact force on the obstacle [N]", extra["f_env"]),
                                    ("load_position", "load position [mm]", 1e3 * trace.q[:, 0]),
                                    ("spring_compression", "spring compression [mm]", 1e3 * extra["x_sp"])):
            result.series.setdefault(stem, (label, {}))[1][name] = (time, values)
    result.series["load_position"][1]["reference"] = (time, 1e3 * trace.q_d[:, 0])
    result.series["load_position"][1]["obstacle"] = (time, np.full(time.shape, 1e3 * contact.position))
    if "impedance" in runs and "baseline" in runs:
        result.metrics["ratio.impedance_over_baseline"] = (
            result.metrics["peak_contact_force_n.impedance"] / result.metrics["peak_contact_force_n.baseline"])
    if "linear" in runs and "baseline" in runs:
        result.metrics["ratio.linear_over_baseline"] = (
            result.metrics["peak_contact_force_n.linear"] / result.metrics["peak_contact_force_n.baseline"])
    result.notes.append(f"obstacle at {contact.position} m ({contact.stiffness:g} N/m, {contact.damping:g} N s/m); "
                        f"static metrics over t in {HSEA_HOLD} s; free-space errors before the first contact and on "
                        "the return once the reference is left of the obstacle")  # fmt: skip
    return result


def hsea_stiff_contact(generated: Path, variant: Variant, progress=None, **kwargs) -> ScenarioResult:
    """HSEA load into a stiff obstacle (20 000 N/mm): impedance vs no impedance vs linear P-V."""
    from vdc_compose.sim.hsea_plant import STIFF

    result = hsea_contact(generated, variant, STIFF, progress, **kwargs)
    result.scenario = "hsea_stiff_contact"
    return result


def hsea_soft_contact(generated: Path, variant: Variant, progress=None, **kwargs) -> ScenarioResult:
    """HSEA load into a soft obstacle (200 N/mm): impedance vs no impedance vs linear P-V."""
    from vdc_compose.sim.hsea_plant import SOFT

    result = hsea_contact(generated, variant, SOFT, progress, **kwargs)
    result.scenario = "hsea_soft_contact"
    return result


for _fn in (hsea_stiff_contact, hsea_soft_contact):
    SCENARIOS[_fn.__name__] = Scenario(_fn.__name__, "hsea_1dof", _fn.__doc__.split("\n")[0], _fn,
                                       {"linear": linear_companion})
