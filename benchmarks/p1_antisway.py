"""P-I's anti-sway experiment as P-I ran it: the gripper's centre of mass driven 0.4 m outwards
by a quintic ramp (1.8 s or 1.6 s), held; the composed VDC with anti-sway against P-I's
baseline, a proportional tip controller blind to the sway (sim/tip_baseline.py). Settling
time as P-I: the gripper's reach stays within 2 % of the 0.4 m step (8 mm) of its final
value, counted from the start of the ramp.

    python benchmarks/p1_antisway.py                         # the table, both ramps
    python benchmarks/p1_antisway.py --sweep-friction 0 30 60 100 150
    python benchmarks/p1_antisway.py --sweep-sway-lambda 4 8 13 20

Runs today's code: the start pose, the TCP kinematics and the settling time of the
anti-sway scenario files (scenarios/anti_sway_*.yaml), the compiled plant, closed_loop.run. The pin
friction and the gains are passed as parameters (a variant copy, controller.set_param).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
VARIANT = REPO / "variants" / "hiab033_grapple.yaml"
GENERATED = REPO / "generated" / "hiab033_grapple"

# The experiment (P-I section 6): 0.4 m outwards from rest; our arm model reaches 3.4 m at
# this height (P-I: 2.4 -> 2.8 m in its crane's coordinates), ramp starts at T0.
START_X, STROKE, HEIGHT, T0 = 3.4, 0.4, -0.3, 1.0
BAND = 0.02 * STROKE  # P-I: "settling time (2 % from final value)" of the 0.4 m step
PAPER = {1.8: {"anti_sway": 3.0, "baseline": 7.5}, 1.6: {"anti_sway": 4.0, "baseline": 10.5}}

# P-I's baseline: "well-tuned p-control" of the tip (P-I section 6); gains per joint, the
# best of the sweep run by ``--sweep-tip-gain`` (see docs/results.md).
TIP_GAINS = {"lift": 2.0, "tilt": 1.0, "telescope": 3.0}
# P-I's anti-sway gain lambda_61 = lambda_63 = 13 (P-I section 6, eq. 30)
SWAY_LAMBDA = 13.0
# The best anti-sway gain of our law on this plant (``--sweep-sway-lambda`` x ``--sweep-tcp-gain``,
# docs/results.md), run as ``anti_sway_tuned``
TUNED_LAMBDA, TUNED_TCP_GAIN = 4.0, 1.25


class CartesianVdc:
    """The composed Cartesian-TCP controller behind closed_loop.run's array interface, the
    references being the TCP's ``x_d, dx_d, ddx_d`` (base frame)."""

    def __init__(self, controller, variant):
        self.controller = controller
        self.joints = [link.joint.name for link in variant.links]
        self.actuators = [a.name for a in variant.actuators]
        self.supply, self.tank = variant.hydraulics.supply_pressure, variant.hydraulics.tank_pressure

    def __call__(self, q, dq, pressures, x_d, dx_d, ddx_d):
        sensors = {"p_s": self.supply, "p_t": self.tank}
        for j, name in enumerate(self.joints):
            sensors[f"q.{name}"], sensors[f"dq.{name}"] = q[j], dq[j]
        for k, name in enumerate(self.actuators):
            sensors[f"p_a.{name}"], sensors[f"p_b.{name}"] = pressures[2 * k], pressures[2 * k + 1]
        references = {}
        for c, axis in enumerate("xyz"):
            references.update({f"x_d.tcp.{axis}": x_d[c], f"dx_d.tcp.{axis}": dx_d[c], f"ddx_d.tcp.{axis}": ddx_d[c]})
        out = self.controller.step(sensors, references)
        return np.array([out[f"u.{a}"] for a in self.actuators]), out["status"]


def with_pin_friction(variant, friction: float | None):
    """The variant with every passive joint's viscous friction set to ``friction`` [N m s/rad]."""
    if friction is None:
        return variant
    links = [link.model_copy(update={"joint": link.joint.model_copy(update={"friction": float(friction)})})
             if link.joint.passive else link for link in variant.links]  # fmt: skip
    return variant.model_copy(update={"links": links})


def vdc(generated: Path, variant, params: dict[str, float]):
    from vdc_compose import Controller

    controller = Controller(generated)
    for name, value in params.items():
        controller.set_param(name, value)
    if controller.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    return CartesianVdc(controller, variant)


@dataclass
class Run:
    settling_s: float
    overshoot_mm: float
    sway_peak_deg: float
    time: np.ndarray
    reach: np.ndarray
    reference: np.ndarray


def start_pose(variant, tcp) -> np.ndarray:
    """The start pose of scenarios/anti_sway_*.yaml: lift and tilt solved for the gripper at
    (START_X, HEIGHT) from the same initial guess, the load hanging at rest."""
    names = [link.joint.name for link in variant.links]
    guess = {"slew": 0.0, "lift": 0.8, "tilt": -1.7, "telescope": 0.3}
    q = np.array([guess.get(name, 0.0) for name in names])
    return tcp.solve(q, [START_X, HEIGHT], [0, 2], [names.index("lift"), names.index("tilt")])


def move_run(variant, make_controller, ramp: float, duration: float, q0=None, seed: int = 1) -> Run:
    """One run of the move: the controller from rest at the start pose; settling of the reach."""
    from vdc_compose.sim.closed_loop import run
    from vdc_compose.sim.kinematics import TcpKinematics
    from vdc_compose.sim.metrics import settling_time
    from vdc_compose.sim.plant import PlantOptions
    from vdc_compose.sim.plant_choice import arm_plant
    from vdc_compose.sim.trajectories import PointToPoint

    tcp = TcpKinematics(variant, variant.reference.tcp_link, tuple(variant.reference.tcp_offset))
    _tcp_positions = lambda _variant, qs: tcp.positions(qs)  # noqa: E731
    q0 = start_pose(variant, tcp) if q0 is None else q0
    x0 = _tcp_positions(variant, q0[None, :])[0]
    goal = x0 + np.array([STROKE, 0.0, 0.0])
    reference = PointToPoint.through([x0, goal], [(T0, T0 + ramp)])
    plant = arm_plant(variant, PlantOptions())
    trace = run(plant, make_controller(q0), reference, duration, q0, seed=seed)
    reach = _tcp_positions(variant, trace.q)[:, 0]
    passive = [i for i, link in enumerate(variant.links) if link.joint.passive]
    sway = np.degrees(np.abs(trace.q[:, passive] - q0[passive]).max()) if passive else 0.0
    return Run(settling_time(trace.time, reach, goal[0], BAND, T0), 1e3 * max(reach.max() - goal[0], 0.0),
               float(sway), trace.time, reach, trace.q_d[:, 0])  # fmt: skip


def sway_gain_parameter(pi_lambda: float, tcp_gain: float) -> float:
    """``references.tcp_sway_gain`` for P-I's anti-sway gain ``pi_lambda``: our law's TCP
    feedback K (x_d - x) sees the sway s in x, so the arm's net sway term is (sway_gain - K) s;
    P-I feeds back the boom tip and adds lambda s (P-I eq. 30, Remark 1)."""
    return pi_lambda + tcp_gain


def experiment(ramp: float, friction: float | None = None, sway_lambda: float = SWAY_LAMBDA,
               tcp_gain: float | None = None, tip_gains: dict | None = None, duration: float = 20.0,
               runs: tuple[str, ...] = ("anti_sway", "baseline"), generated: Path = GENERATED,
               params: dict[str, float] | None = None) -> dict[str, Run]:  # fmt: skip
    """Both runs of the move of ``ramp`` s on the grapple variant with the given pin friction
    (None: the variant's), P-I's anti-sway gain ``sway_lambda``, the TCP gain (None: the
    variant's), further controller ``params`` by manifest name and the baseline's tip gains."""
    from vdc_compose.sim.tip_baseline import TipProportionalController
    from vdc_compose.variant import load_variant

    variant = with_pin_friction(load_variant(VARIANT), friction)
    tcp_gain = variant.reference.gain if tcp_gain is None else tcp_gain
    params = {
        "references.tcp_gain": tcp_gain,
        "references.tcp_sway_gain": sway_gain_parameter(sway_lambda, tcp_gain),
        **(params or {}),
    }
    out = {}
    for i, name in enumerate(runs):
        if name == "anti_sway":

            def make(q0):
                return vdc(generated, variant, params)
        elif name == "anti_sway_tuned":
            tuned = {**params, "references.tcp_gain": TUNED_TCP_GAIN,
                     "references.tcp_sway_gain": sway_gain_parameter(TUNED_LAMBDA, TUNED_TCP_GAIN)}  # fmt: skip

            def make(q0, tuned=tuned):
                return vdc(generated, variant, tuned)
        else:

            def make(q0):
                return TipProportionalController(variant, q0, tip_gains or TIP_GAINS)

        out[name] = move_run(variant, make, ramp, duration, seed=1 + i)
    return out


def plot(result: dict[str, Run], ramp: float, path: Path) -> None:
    """The gripper's reach against time: the reference and every run, with P-I's 2 % band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=110)
    first = next(iter(result.values()))
    ax.plot(first.time - T0, first.reference, "k-", lw=1.2, label="reference")
    styles = {"anti_sway": ("--", "anti-sway, P-I's gain 13"), "anti_sway_tuned": ("-.", "anti-sway, tuned gains"),
              "baseline": (":", "P tip control, no anti-sway")}  # fmt: skip
    for name, r in result.items():
        style, label = styles.get(name, ("-.", name))
        settle = f"{r.settling_s:.2f} s" if math.isfinite(r.settling_s) else "not settled"
        ax.plot(r.time - T0, r.reach, style, lw=1.6, label=f"{label}: {settle}")
    goal = first.reference[-1]
    ax.axhspan(goal - BAND, goal + BAND, color="0.85", label="2 % band")
    ax.set_xlabel("time from the start of the ramp [s]")
    ax.set_ylabel("gripper centre of mass, reach x [m]")
    ax.set_title(f"P-I anti-sway, {ramp:g} s quintic ramp (0.4 m)")
    ax.set_xlim(-0.5, first.time[-1] - T0)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _fmt(value: float) -> str:
    return f"{value:6.2f}" if math.isfinite(value) else "   inf"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ramps", type=float, nargs="+", default=[1.8, 1.6])
    parser.add_argument("--friction", type=float, default=None, help="pin friction [N m s/rad]; default: variant's")
    parser.add_argument("--sway-lambda", type=float, default=SWAY_LAMBDA, help="P-I's anti-sway gain [1/s]")
    parser.add_argument("--tcp-gain", type=float, default=None)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--tip-gains", type=float, nargs=3, default=None, metavar=("LIFT", "TILT", "TELESCOPE"),
                        help="the baseline's k_p of lift, tilt, telescope")  # fmt: skip
    parser.add_argument("--sweep-friction", type=float, nargs="*", default=None)
    parser.add_argument("--sweep-sway-lambda", type=float, nargs="*", default=None)
    parser.add_argument("--sweep-tcp-gain", type=float, nargs="*", default=None)
    parser.add_argument("--sweep-tip-gain", type=float, nargs="*", default=None,
                        help="scale factors of the baseline's tip gains")  # fmt: skip
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a controller parameter by manifest name, e.g. lift_cylinder.force_gain=3e-6")  # fmt: skip
    parser.add_argument("--plot", type=Path, default=None, help="write p1_antisway_<ramp>.png into this folder")
    args = parser.parse_args(argv)
    sweeps = [("friction", args.sweep_friction, ("anti_sway", "baseline")),
              ("sway_lambda", args.sweep_sway_lambda, ("anti_sway",)),
              ("tcp_gain", args.sweep_tcp_gain, ("anti_sway",)),
              ("tip_gain", args.sweep_tip_gain, ("baseline",))]  # fmt: skip
    every = ("anti_sway", "anti_sway_tuned", "baseline")
    sweep = next(((k, v, r) for k, v, r in sweeps if v), ("-", [None], every))
    key, values, runs = sweep
    print(f"{key:>10} {'ramp':>5} {'run':>10} {'settle_s':>8} {'paper_s':>7} {'ratio':>6} "
          f"{'overshoot_mm':>12} {'sway_deg':>8}")  # fmt: skip
    for value in values:
        for ramp in args.ramps:
            tip = dict(zip(("lift", "tilt", "telescope"), args.tip_gains)) if args.tip_gains else dict(TIP_GAINS)
            kwargs = dict(friction=args.friction, sway_lambda=args.sway_lambda, tcp_gain=args.tcp_gain,
                          duration=args.duration, runs=runs, tip_gains=tip,
                          params={k: float(v) for k, v in (p.split("=", 1) for p in args.param)})  # fmt: skip
            if key in ("friction", "sway_lambda", "tcp_gain"):
                kwargs[key] = value
            if key == "tip_gain":
                kwargs["tip_gains"] = {j: g * value for j, g in tip.items()}
            result = experiment(ramp, **kwargs)
            if args.plot is not None:
                plot(result, ramp, args.plot / f"p1_antisway_{str(ramp).replace('.', '_')}s.png")
            for name, r in result.items():
                paper = PAPER.get(ramp, {}).get(name.removesuffix("_tuned"), math.nan)
                print(f"{value if value is not None else '-':>10} {ramp:5.2f} {name:>10} {_fmt(r.settling_s):>8} "
                      f"{paper:7.2f} {_fmt(r.settling_s / paper):>6} {r.overshoot_mm:12.1f} "
                      f"{r.sway_peak_deg:8.2f}", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
