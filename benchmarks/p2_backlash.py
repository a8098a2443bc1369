"""P-II's backlash experiment over slew-bearing friction and gap size: the shipped scenario file
(scenarios/backlash_3s.yaml or backlash_6s.yaml: four cycles 0 -> 10 -> 0 -> -10 -> 0 deg) with
the plant's gap and bearing friction set per cell, the composed VDC with its adaptive backlash
inverse against the same controller with the inverse off, on the P-II rig (hiab033_backlash:
the 90 kg gripper with its 150 kg load). Prints one Markdown table row per cell.

    python benchmarks/p2_backlash.py                                   # the P-II tables (3 s ramps)
    python benchmarks/p2_backlash.py --ramp 6 --friction 100 --gap 0.0027
    python benchmarks/p2_backlash.py --rate 1e4 --friction 0 100      # another adaptation rate (c_r, c_l)

Steady state: mean |q_d - q| over the last second of every hold, in encoder counts (16384 per
revolution, P-II's encoder) and deg; RMSE over the whole run; learned gap c_r - c_l of the
compensated run's final theta_bc against the plant's true gap.
"""

from __future__ import annotations

import argparse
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
                  stribeck_ratio: float) -> Path:  # fmt: skip
    """The shipped scenario file with this cell's plant (and adaptation rate, if given)."""
    data = yaml.safe_load((REPO / "scenarios" / f"backlash_{ramp:g}s.yaml").read_text())
    block = data["plant"]["backlash"]
    block["gap"] = gap
    block["bearing_friction"] = {**block.get("bearing_friction", {}), "coulomb": friction,
                                 "stribeck_ratio": stribeck_ratio}  # fmt: skip
    if rate is not None:
        for spec in data["controllers"]:
            if spec.get("backlash_inverse", True):
                spec.setdefault("params", {})["references.backlash_slew_rate_dt"] = rate_dt(rate)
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


def cell(ramp: float, friction: float, gap: float, rate: list[float] | None, stribeck_ratio: float) -> dict:
    """The metrics of one (friction, gap) cell."""
    from vdc_compose.pipeline import simulate

    with tempfile.TemporaryDirectory() as folder:
        result = simulate(VARIANT, scenario_file(Path(folder), ramp, friction, gap, rate, stribeck_ratio)).result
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
        "learned": learned, "per_cycle": per_cycle,
        "theta": (m["theta_bc_final.inverse_slope"], m["theta_bc_final.right_offset"], m["theta_bc_final.left_offset"]),
    }  # fmt: skip


HEADER = ("| friction [N m] | gap [mrad] | ss comp [counts] | ss base [counts] | ss ratio | ss last cycle ratio "
          "| RMSE comp [deg] | RMSE base [deg] | learned gap [mrad] | learned / true | learned gap after cycles 1-4 "
          "[mrad] | theta_bc final |\n|---|---|---|---|---|---|---|---|---|---|---|---|")  # fmt: skip


def row(c: dict) -> str:
    ratio = c["ss_comp"] / c["ss_base"] if c["ss_base"] else float("nan")
    last = c["ss_last_comp"] / c["ss_last_base"] if c["ss_last_base"] else float("nan")
    theta = ", ".join(f"{v:.4g}" for v in c["theta"])
    return (f"| {c['friction']:g} | {c['gap'] * 1e3:.2f} | {c['ss_comp'] * COUNTS_PER_DEG:.2f} "
            f"| {c['ss_base'] * COUNTS_PER_DEG:.2f} | {ratio:.2f} | {last:.2f} | {c['rmse_comp']:.4f} "
            f"| {c['rmse_base']:.4f} | {c['learned'] * 1e3:.3f} | {c['learned'] / c['gap']:.2f} "
            f"| {', '.join(f'{g * 1e3:.2f}' for g in c['per_cycle'])} | [{theta}] |")  # fmt: skip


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
    args = parser.parse_args(argv)
    rate = None if args.rate is None else [args.slope_rate, args.rate]
    print(HEADER, flush=True)
    for gap in args.gap:
        for friction in args.friction:
            print(row(cell(args.ramp, friction, gap, rate, args.stribeck_ratio)), flush=True)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
