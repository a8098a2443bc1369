"""P-II's backlash experiment over slew-bearing friction and gap size: the shipped scenario file
(scenarios/backlash_3s.yaml or backlash_6s.yaml: four cycles 0 -> 10 -> 0 -> -10 -> 0 deg) with
the plant's gap and bearing friction set per cell, the composed VDC with its adaptive backlash
inverse against the same controller with the inverse off, on the P-II rig (hiab033_backlash:
the 90 kg gripper with its 150 kg load). Prints one Markdown table row per cell.

    python benchmarks/p2_backlash.py                                   # the P-II tables (3 s ramps)
    python benchmarks/p2_backlash.py --ramp 6 --friction 100 --gap 0.0027
    python benchmarks/p2_backlash.py --rate 1e4 --friction 0 100      # another adaptation rate (c_r, c_l)
    python benchmarks/p2_backlash.py --plant compiled --gap 0 0.0027 0.0054 --friction 0 130   # the gap's part
    python benchmarks/p2_backlash.py --plant compiled --switch 0.001 0.003 --friction 0 130    # eta_c(0) ~ 0
    python benchmarks/p2_backlash.py --plant compiled --bearing-feedforward --friction 130     # friction known

``--switch`` sets both runs' eta_c width and offset x_o (P-II eq. 52; the variant's
0.005 and 0.0005 rad/s give eta_c(0) = 0.45, the sharp 0.001 and 0.003 give 0.002, P-II eq. 51's
v_bc = u_tr / m at rest); ``--bearing-feedforward`` adds the bearing's Coulomb torque over u_p to
the piston Coulomb friction of both controllers (P-II eqs. 38-39's friction model told the
bearing's friction); ``--encoder-counts`` the encoder's counts per revolution; ``--plant
compiled`` the same plant equations stepped in C (sim/compiled_gear_backlash.py, about 30 s a
cell against 2-5 min for the Python plant). ``--drive-side-position`` is an experiment, not a
shipped option: both controllers read the slew position on the drive side of the gap (the rack's
angle x_c / u_p, as a linear sensor on the rack would) and its velocity on the load side (the
encoder's), ideal sensors; it patches the compiled plant's sensed channels and the run's sensor
options in this process (needs ``--plant compiled``); ``--ideal-sensors`` its control (ideal
sensors, load side).

Steady state: mean |q_d - q| over the last second of every hold, in encoder counts (16384 per
revolution, P-II's encoder) and deg; RMSE over the whole run; learned gap c_r - c_l of the
compensated run's final theta_bc against the plant's true gap, and the largest c_r - c_l the run reached
(the offsets move with the tracking error within every move, docs/results.md).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
VARIANT = REPO / "variants" / "hiab033_backlash.yaml"
COUNTS_PER_DEG = 16384 / 360.0
CYCLES = 4  # 0 -> 10 -> 0 -> -10 -> 0 deg, four times


def scenario_file(folder: Path, ramp: float, friction: float, gap: float, rate: list[float] | None,
                  stribeck_ratio: float, switch: tuple[float, float] | None = None,
                  bearing_feedforward: bool = False, encoder_counts: int | None = None) -> Path:  # fmt: skip
    """The shipped scenario file with this cell's plant (and adaptation rate, eta_c switch of the
    compensated run, bearing friction feedforward of both runs, encoder, if given)."""
    data = yaml.safe_load((REPO / "scenarios" / f"backlash_{ramp:g}s.yaml").read_text())
    block = data["plant"]["backlash"]
    block["gap"] = gap
    block["bearing_friction"] = {**block.get("bearing_friction", {}), "coulomb": friction,
                                 "stribeck_ratio": stribeck_ratio}  # fmt: skip
    if rate is not None:
        for spec in data["controllers"]:
            if spec.get("backlash_inverse", True):
                spec.setdefault("params", {})["references.backlash_slew_rate_dt"] = rate_dt(rate)
    if switch is not None:  # both runs: the baseline's law keeps eta_c (its c_k is zeroed, scenario_run._backlash_off)
        for spec in data["controllers"]:
            spec.setdefault("params", {})["references.backlash_slew_switch"] = switch_values(switch)
    if bearing_feedforward:
        for spec in data["controllers"]:
            spec.setdefault("params", {}).update(friction_feedforward(friction))
    if encoder_counts is not None:
        data["plant"].setdefault("sensors", {})["encoder_counts"] = encoder_counts
    data["name"] = f"p2_f{friction:g}_g{gap * 1e4:g}".replace(".", "_")
    data["acceptance"] = []
    path = folder / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def rate_dt(rate: list[float]) -> list[float]:
    """``rho_i Ts`` of the backlash kind for the adaptation rates ``[slope, offsets]`` (kinds/backlash.py:
    rate x half-width of the bounds squared x Ts), the variant's bounds."""
    from vdc_compose.variant import load_variant

    spec = next(a for a in load_variant(VARIANT).actuators if getattr(a, "backlash", None) is not None).backlash
    rates = (rate[0], rate[1], rate[1])
    return [r * ((u - lo) / 2) ** 2 * 1e-3 for r, lo, u in zip(rates, spec.lower, spec.upper)]


def _slew_spec():
    from vdc_compose.variant import load_variant

    return next(a for a in load_variant(VARIANT).actuators if getattr(a, "backlash", None) is not None)


def switch_values(switch: tuple[float, float]) -> list[float]:
    """``references.backlash_slew_switch`` with eta_c's width and offset replaced, c_eta_s and
    c_k the variant's."""
    spec = _slew_spec().backlash
    return [float(switch[0]), float(switch[1]), spec.selective_gain, spec.jump_gain]


def friction_feedforward(friction: float) -> dict:
    """The slew's piston friction of the controller with the bearing's Coulomb torque over u_p
    added to F_Cp and F_Cn (the upper bounds widened to hold it)."""
    spec = _slew_spec()
    f = spec.cylinder.friction
    extra = friction / spec.gear_ratio
    nominal = [f.coulomb_positive + extra, f.coulomb_negative + extra, f.viscous_positive, f.viscous_negative]
    return {"slew_actuator.friction": nominal,
            "slew_actuator.friction_upper": [max(2 * v, 1.0) for v in nominal]}  # fmt: skip


@contextlib.contextmanager
def drive_side_position(position: bool = True):
    """The experiment ``--drive-side-position``, while the context lasts: the compiled geared
    plant reports every gear's drive-side angle ``theta_m`` as its joint's position (the joint's
    rate stays the load's), and the sensors are ideal (no quantisation: the velocity is the rate
    channel, not the difference of positions). ``position=False``: only the ideal sensors
    (``--ideal-sensors``, the experiment's control). Both are restored on exit."""
    import dataclasses

    import vdc_compose.sim.scenario_run as scenario_run
    from vdc_compose.sim.block_loop import Channels
    from vdc_compose.sim.compiled_gear_backlash import CompiledGearBacklashPlant

    def sensed_channels(self):
        arm = Channels.arm(self.n, len(self.actuators))
        positions = list(arm.positions)
        for k, (i, _) in self.racks.items():
            positions[self.actuators[k].joint_index] = (i, -1, 0.0)
        return Channels(tuple(positions), arm.rates, arm.pressures)

    options = scenario_run.SensorOptions
    had = "sensed_channels" in CompiledGearBacklashPlant.__dict__
    saved = CompiledGearBacklashPlant.__dict__.get("sensed_channels")

    def ideal(**values):
        return dataclasses.replace(options(**values), ideal=True)

    if position:
        CompiledGearBacklashPlant.sensed_channels = sensed_channels
    scenario_run.SensorOptions = ideal
    try:
        yield
    finally:
        scenario_run.SensorOptions = options
        if position:
            if had:
                CompiledGearBacklashPlant.sensed_channels = saved
            else:
                del CompiledGearBacklashPlant.sensed_channels


def cell(ramp: float, friction: float, gap: float, rate: list[float] | None, stribeck_ratio: float,
         switch: tuple[float, float] | None = None, bearing_feedforward: bool = False,
         encoder_counts: int | None = None, plant: str = "auto") -> dict:  # fmt: skip
    """The metrics of one (friction, gap) cell."""
    from vdc_compose.pipeline import simulate

    with tempfile.TemporaryDirectory() as folder:
        path = scenario_file(Path(folder), ramp, friction, gap, rate, stribeck_ratio, switch, bearing_feedforward,
                             encoder_counts)  # fmt: skip
        result = simulate(VARIANT, path, plant=plant).result
    m = result.metrics
    learned = m["theta_bc_final.right_offset"] - m["theta_bc_final.left_offset"]
    trace = result.runs["compensated"]
    gap_series = (trace.signals["theta_hat.backlash_slew.right_offset"]
                  - trace.signals["theta_hat.backlash_slew.left_offset"])  # fmt: skip
    cycle = (trace.time[-1] - 0.5) / CYCLES
    per_cycle = [float(gap_series[min(np.searchsorted(trace.time, 0.5 + k * cycle), len(gap_series) - 1)])
                 for k in range(1, CYCLES + 1)]  # fmt: skip
    return {
        "friction": friction, "gap": gap,
        "ss_comp": m["steady_state_error_deg.compensated"], "ss_base": m["steady_state_error_deg.baseline"],
        "ss_last_comp": m["steady_state_error_deg_last_cycle.compensated"],
        "ss_last_base": m["steady_state_error_deg_last_cycle.baseline"],
        "rmse_comp": m["rmse_deg.compensated.slew"], "rmse_base": m["rmse_deg.baseline.slew"],
        "learned": learned, "per_cycle": per_cycle, "peak": float(np.max(gap_series)),
        "theta": (m["theta_bc_final.inverse_slope"], m["theta_bc_final.right_offset"], m["theta_bc_final.left_offset"]),
    }  # fmt: skip


HEADER = ("| friction [N m] | gap [mrad] | ss comp [counts] | ss base [counts] | ss ratio | ss last cycle ratio "
          "| RMSE comp [deg] | RMSE base [deg] | learned gap [mrad] | learned / true | learned gap after cycles 1-4 "
          "[mrad] | theta_bc final | peak learned gap [mrad] |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|")  # fmt: skip


def row(c: dict) -> str:
    ratio = c["ss_comp"] / c["ss_base"] if c["ss_base"] else float("nan")
    last = c["ss_last_comp"] / c["ss_last_base"] if c["ss_last_base"] else float("nan")
    theta = ", ".join(f"{v:.4g}" for v in c["theta"])
    share = c["learned"] / c["gap"] if c["gap"] else float("inf")
    return (f"| {c['friction']:g} | {c['gap'] * 1e3:.2f} | {c['ss_comp'] * COUNTS_PER_DEG:.2f} "
            f"| {c['ss_base'] * COUNTS_PER_DEG:.2f} | {ratio:.2f} | {last:.2f} | {c['rmse_comp']:.4f} "
            f"| {c['rmse_base']:.4f} | {c['learned'] * 1e3:.3f} | {share:.2f} "
            f"| {', '.join(f'{g * 1e3:.2f}' for g in c['per_cycle'])} | [{theta}] "
            f"| {c['peak'] * 1e3:.2f} |")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ramp", type=float, default=3.0, choices=(3.0, 6.0), help="ramp time of the file [s]")
    parser.add_argument("--friction", type=float, nargs="+", default=[0.0, 50.0, 100.0, 300.0],
                        help="Coulomb torque of the slew bearing [N m]")  # fmt: skip
    parser.add_argument("--gap", type=float, nargs="+", default=[0.0027, 0.0054], help="true gear gap [rad]")
    parser.add_argument("--stribeck-ratio", type=float, default=1.3, help="breakaway over Coulomb torque")
    parser.add_argument("--rate", type=float, default=None, help="adaptation rate of the offsets c_r, c_l "
                        "(default: the scenario's, else the variant's)")  # fmt: skip
    parser.add_argument("--slope-rate", type=float, default=0.0, help="adaptation rate of 1/m with --rate")
    parser.add_argument("--switch", type=float, nargs=2, default=None, metavar=("WIDTH", "OFFSET"),
                        help="eta_c width and offset x_o of both runs [rad/s] (P-II eq. 52)")
    parser.add_argument("--bearing-feedforward", action="store_true",
                        help="both controllers told the bearing's Coulomb friction (added to the piston's)")
    parser.add_argument("--encoder-counts", type=int, default=None, help="encoder counts per revolution")
    parser.add_argument("--plant", choices=("auto", "compiled", "python"), default="auto",
                        help="plant implementation (auto: Python for the gear gap)")
    parser.add_argument("--drive-side-position", action="store_true",
                        help="experiment: the controllers read the rack's angle as the slew position (ideal sensors; "
                        "with --plant compiled)")  # fmt: skip
    parser.add_argument("--ideal-sensors", action="store_true",
                        help="experiment: ideal sensors, load side (the control of --drive-side-position)")
    args = parser.parse_args(argv)
    if args.drive_side_position or args.ideal_sensors:
        if args.plant != "compiled":
            parser.error("--drive-side-position and --ideal-sensors patch the compiled run: add --plant compiled")
    experiment = (drive_side_position(args.drive_side_position) if args.drive_side_position or args.ideal_sensors
                  else contextlib.nullcontext())  # fmt: skip
    rate = None if args.rate is None else [args.slope_rate, args.rate]
    print(HEADER, flush=True)
    with experiment:
        for gap in args.gap:
            for friction in args.friction:
                print(row(cell(args.ramp, friction, gap, rate, args.stribeck_ratio, args.switch,
                               args.bearing_feedforward, args.encoder_counts, args.plant)), flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
