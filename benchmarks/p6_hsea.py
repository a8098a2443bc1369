"""P-VI's HSEA free-space error, taken apart: which term of our plant and loop makes the load
lag its reference (scenarios/hsea_*_contact.yaml: 4.9 / 4.5 mm out / back, P-VI 1.4 / 1.8 mm),
and whether the position-control baseline (D_d = 0) is stable. Markdown tables.

    python benchmarks/p6_hsea.py                      # every table (1-2 minutes)
    python benchmarks/p6_hsea.py --table terms        # free-space error with one term removed at a time
    python benchmarks/p6_hsea.py --table sweep        # ... over the reference speed, D_x, K_O
    python benchmarks/p6_hsea.py --table stability    # the D_d = 0 baseline's 11 Hz mode at rest

The runs are the contact files' reference (quintic 0.10 -> 0.302 m in 4 s, hold, back) without
the obstacle, the composed hsea_1dof C, the compiled plant, closed_loop.run, and the free-space
error of sim/window_metrics.py (largest |q_d - q| on the way out and back).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
VARIANT = REPO / "variants" / "hsea_1dof.yaml"
START, END, MOVE_S, HOLD_S = 0.10, 0.302, 4.0, 7.0
NO_RAIL = {"rail_coulomb": 0.0, "rail_viscous": 0.0}
PAPER = (1.4, 1.8)  # P-VI section VI: free-space load position error, positive / negative [mm]


def _setup():
    from vdc_compose.pipeline import compose
    from vdc_compose.runtime.build import cache_dir
    from vdc_compose.variant import load_variant

    return load_variant(VARIANT), compose(VARIANT, cache_dir() / "generated").target


VARIANT_MODEL, GENERATED = None, None


def run(params=None, sensors=None, plant_variant=None, options=None, move_s=MOVE_S, points=None, duration=None):
    """One closed-loop run of the composed controller; the trace and its reference."""
    from vdc_compose import Controller
    from vdc_compose.sim.closed_loop import VdcLoopController
    from vdc_compose.sim.closed_loop import run as close_loop
    from vdc_compose.sim.compiled_plant import make_arm_plant
    from vdc_compose.sim.hsea_plant import HseaPlantOptions
    from vdc_compose.sim.sensors import SensorOptions
    from vdc_compose.sim.series_elastic_rig import SeriesElasticRig
    from vdc_compose.sim.trajectories import PointToPoint

    global VARIANT_MODEL, GENERATED
    if GENERATED is None:
        VARIANT_MODEL, GENERATED = _setup()
    controller = Controller(GENERATED)
    for name, value in (params or {}).items():
        controller.set_param(name, value)
    if controller.reset() != 0:
        raise RuntimeError(f"the controller refused the parameters {params}")
    plant = make_arm_plant(plant_variant or VARIANT_MODEL, HseaPlantOptions(**(options or {})), "compiled", "hsea")
    rig = SeriesElasticRig(plant)
    loop = VdcLoopController(controller, ["load"], ["hsea"], rig.supply, rig.tank, extra_sensors=rig.extra_sensors)
    if points is None:
        t1, t2 = 0.5 + move_s, 0.5 + move_s + HOLD_S
        points, times = [[START], [END], [START]], [(0.5, t1), (t2, t2 + move_s)]
        duration = t2 + move_s + 1.0
    else:
        points, times = points
    reference = PointToPoint.through(points, times)
    sensors = sensors or SensorOptions(prismatic_resolution=1e-6, filter_hz=24.0)  # the contact files' sensors
    trace = close_loop(rig, loop, reference, duration, points[0], sensors, seed=1, outputs=("f_e.load",),
                       probes={"wall_force": rig.wall_force})  # fmt: skip
    return trace, reference


def free_space_mm(**kwargs) -> tuple[float, float]:
    """Largest free-space error out and back [mm], as the scenarios' free_space_error metric."""
    from vdc_compose.sim.window_metrics import free_space_error

    trace, reference = run(**kwargs)
    return free_space_error(trace, 0, reference.segments, math.inf, 0.5, True)


def _valve(hz: float):
    global VARIANT_MODEL, GENERATED
    if GENERATED is None:
        VARIANT_MODEL, GENERATED = _setup()
    actuator = VARIANT_MODEL.actuators[0]
    valve = actuator.valve.model_copy(update={"natural_frequency": hz})
    return VARIANT_MODEL.model_copy(update={"actuators": [actuator.model_copy(update={"valve": valve})]})


def _terms() -> dict[str, dict]:
    """The terms that make the load lag, each as the run arguments that remove it."""
    from vdc_compose.sim.sensors import SensorOptions

    return {
        "24 Hz rate and pressure filters, 1 um encoders (ideal sensors)": {"sensors": SensorOptions(ideal=True)},
        "rail friction of the load, 20 N + 50 N s/m, not in the controller (none)": {"options": NO_RAIL},
        "impedance term D_d f_e: the spring carries the load's inertia (D_d = 0)":
            {"params": {"references.impedance_load": 0.0}},
        "30 Hz spool of the valve (300 Hz)": {"plant_variant": _valve(300.0)},
        "8 Hz filter of the force derivatives (80 Hz)":
            {"params": {"hsea.derivative_filter": math.exp(-2 * math.pi * 80.0 * 1e-3)}},
    }  # fmt: skip


def _merged(parts: list[dict]) -> dict:
    out: dict = {}
    for part in parts:
        for key, value in part.items():
            out[key] = {**out.get(key, {}), **value} if key in ("params", "options") else value
    return out


def terms_table() -> list[str]:
    terms = _terms()
    rows = ["| run (impedance, P-VI's D_x 1.75, D_d 5e-5) | out [mm] | back [mm] |", "|---|---|---|"]

    def row(label, kwargs):
        out, back = free_space_mm(**kwargs)
        rows.append(f"| {label} | {out:.2f} | {back:.2f} |")

    row("shipped (the contact files)", {})
    for label, kwargs in terms.items():
        row(f"without: {label}", kwargs)
    everything = _merged(list(terms.values()))
    row("all five removed", everything)
    for label in terms:
        others = _merged([v for k, v in terms.items() if k != label])
        row(f"all removed but: {label}", others)
    rows.append(f"| P-VI | {PAPER[0]} | {PAPER[1]} |")
    return rows


def sweep_table() -> list[str]:
    rows = ["| change (impedance, all else shipped) | out [mm] | back [mm] |", "|---|---|---|"]
    for move_s in (2.0, 4.0, 8.0, 16.0):
        out, back = free_space_mm(move_s=move_s)
        peak = 1.875 * (END - START) / move_s
        rows.append(f"| move in {move_s:g} s (peak {1e3 * peak:.0f} mm/s) | {out:.2f} | {back:.2f} |")
    for d_x in (3.5, 7.0, 8.0, 14.0):
        out, back = free_space_mm(params={"references.lambda_load": d_x})
        rows.append(f"| D_x {d_x:g} 1/s (K_O D_x {12e3 * d_x / 1e3:.0f} kN/m) | {out:.2f} | {back:.2f} |")
    for k_o in (6000.0, 24000.0, 48000.0):
        out, back = free_space_mm(params={"load.velocity_gain": [k_o] * 6})
        rows.append(f"| K_O {k_o:g} N s/m (K_O D_x {1.75 * k_o / 1e3:.0f} kN/m) | {out:.2f} | {back:.2f} |")
    for hz in (100.0, 1000.0):
        from vdc_compose.sim.sensors import SensorOptions

        out, back = free_space_mm(sensors=SensorOptions(prismatic_resolution=1e-6, filter_hz=hz))
        rows.append(f"| rate filters at {hz:g} Hz | {out:.2f} | {back:.2f} |")
    return rows


def stability_table() -> list[str]:
    """At rest at 0.10 m, a 0.1 mm step, rail friction off (it hides the mode at rest): the spring
    force's peak-to-peak in the 2nd and the 4th second."""
    rows = ["| run (rail friction off) | f_e p-p 1-2 s [N] | f_e p-p 3-4 s [N] |", "|---|---|---|"]
    position = {"references.impedance_load": 0.0}
    cases = [
        ("impedance (D_d 5e-5, shipped)", {}),
        ("position control (D_d 0, shipped K_O 12 000)", position),
        ("D_d 0, K_O 6000", {**position, "load.velocity_gain": [6000.0] * 6}),
        ("D_d 0, K_O 3000", {**position, "load.velocity_gain": [3000.0] * 6}),
        ("D_d 0, force derivatives unfiltered", {**position, "hsea.derivative_filter": 0.0}),
        ("D_d 0, force derivatives unfiltered, K_O 24 000",
         {**position, "hsea.derivative_filter": 0.0, "load.velocity_gain": [24000.0] * 6}),
        ("D_d 1e-5", {"references.impedance_load": 1e-5}),
        ("D_d 2e-5", {"references.impedance_load": 2e-5}),
        ("D_d 5e-5, K_O 48 000", {"load.velocity_gain": [48000.0] * 6}),
    ]  # fmt: skip
    for label, params in cases:
        trace, _ = run(params=params, options=NO_RAIL, points=([[START], [START + 1e-4]], [(0.5, 0.6)]), duration=4.0)
        force, t = trace.signals["f_e.load"], trace.time
        early, late = (np.ptp(force[(t >= a) & (t < a + 1.0)]) for a in (1.0, 3.0))
        rows.append(f"| {label} | {early:.0f} | {late:.0f} |")
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", choices=("terms", "sweep", "stability", "all"), default="all")
    args = parser.parse_args(argv)
    tables = {"terms": terms_table, "sweep": sweep_table, "stability": stability_table}
    for name, table in tables.items():
        if args.table in (name, "all"):
            print("\n".join(table()), end="\n\n", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
