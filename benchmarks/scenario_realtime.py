"""Real-time factor of every shipped scenario on the compiled plant, and where the time goes.

Each scenario runs through ``pipeline.simulate`` (compose cached; the time spent finding or
building plant, controller and loop-driver libraries is subtracted), by default in C blocks
of periods (sim/block_loop.py); ``--loop python`` runs the Python reference loop, ``--loop
both`` runs each scenario in both, one after the other, and prints their ratio.

Python loop: wall time split into the plant's C (every call of a compiled plant function,
including its buffer copies), the generated controller (the loop's controller call: the C
step and its array or dict marshalling) and the rest (sensors, references, traces, metrics).
Block loop: the C blocks (sensor model, controller step or the baselines' C laws, the tip
baseline's included, plant step, records), a controller in Python called back from them
("control": the tip baseline with ``--loop python`` only, none of the shipped runs in
blocks), the references and hook signals evaluated ahead in Python, and the rest (set-up,
probes, metrics, TCP paths).

    nice python benchmarks/scenario_realtime.py                       # every shipped scenario
    nice python benchmarks/scenario_realtime.py --loop both arm_tracking
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

SHIPPED = {  # scenario -> variant it is written for
    "arm_tracking": "hiab033_arm",
    "floating_base_waves": "hiab033_floating",
    "anti_sway_1_8s": "hiab033_grapple",
    "anti_sway_1_6s": "hiab033_grapple",
    "backlash_6s": "hiab033_backlash",
    "backlash_3s": "hiab033_backlash",
    "wrist_fixed_tip": "hiab033_wrist",
    "wrist_moving_tip": "hiab033_wrist",
    "hsea_stiff_contact": "hsea_1dof",
    "hsea_soft_contact": "hsea_1dof",
}


class _Clock:
    """Accumulated seconds of the outermost calls of the wrapped functions."""

    def __init__(self):
        self.seconds, self.depth = 0.0, 0

    def wrap(self, owner, name: str) -> None:
        original = getattr(owner, name)
        clock = self

        def timed(*args, **kwargs):
            if clock.depth:
                return original(*args, **kwargs)
            clock.depth += 1
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                clock.seconds += time.perf_counter() - start
                clock.depth -= 1

        setattr(owner, name, timed)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenarios", nargs="*", default=list(SHIPPED))
    parser.add_argument("--plant", default="auto", choices=["auto", "compiled", "python"])
    parser.add_argument("--loop", default="auto", choices=["auto", "python", "both"],
                        help="auto: C blocks where allowed; python: the reference loop; both: both")  # fmt: skip
    args = parser.parse_args(argv)

    from vdc_compose import pipeline
    from vdc_compose.runtime.controller import Controller
    from vdc_compose.sim import block_loop, closed_loop, compiled_plant

    plant_clock, controller_clock, build_clock = _Clock(), _Clock(), _Clock()
    block_clock, ahead_clock = _Clock(), _Clock()
    build_clock.wrap(compiled_plant, "_library")  # finding or building a plant library: not simulation
    build_clock.wrap(block_loop, "driver")  # nor the loop driver's
    from vdc_compose.runtime import controller as controller_module

    build_clock.wrap(controller_module, "build_shared_library")  # nor compiling a controller
    plant_clock.wrap(compiled_plant._Call, "__call__")
    controller_clock.wrap(closed_loop.VdcLoopController, "__call__")
    controller_clock.wrap(Controller, "step")
    from vdc_compose.sim import scenario_run

    controller_clock.wrap(scenario_run._TipLoop, "__call__")  # the tip baseline in Python (the Python loop)
    block_clock.wrap(block_loop.BlockLoop, "_drive")
    ahead_clock.wrap(block_loop.BlockLoop, "_ahead")
    clocks = (plant_clock, controller_clock, build_clock, block_clock, ahead_clock)
    loops = ["python", "auto"] if args.loop == "both" else [args.loop]
    load = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}; plant {args.plant}")
    print(f"{'scenario':22s} {'loop':6s} {'simulated':>9s} {'wall':>7s} {'x real':>7s}   {'plant C':>7s} "
          f"{'control':>7s} {'C block':>7s} {'ahead':>7s} {'Python':>7s}   (seconds)")  # fmt: skip
    for name in args.scenarios:
        variant = REPO / "variants" / f"{SHIPPED[name]}.yaml"
        factors = {}
        for loop in loops:
            for clock in clocks:
                clock.seconds = 0.0
            token = closed_loop.LOOP_KIND.set(loop)
            try:
                result = pipeline.simulate(variant, name, plant=args.plant)
            finally:
                closed_loop.LOOP_KIND.reset(token)
            wall = result.wall_s - build_clock.seconds  # the run, without compose and library builds
            simulated = result.simulated_s
            factors[loop] = simulated / wall
            block_clock.seconds -= controller_clock.seconds if loop != "python" else 0.0  # call-backs: control
            parts = (plant_clock, controller_clock, block_clock, ahead_clock)
            rest = wall - sum(clock.seconds for clock in parts)
            label = "python" if loop == "python" else "blocks"
            print(f"{name:22s} {label:6s} {simulated:8.1f}s {wall:6.1f}s {factors[loop]:6.1f}x   "
                  + " ".join(f"{clock.seconds:7.1f}" for clock in parts) + f" {rest:7.1f}", flush=True)  # fmt: skip
        if len(loops) == 2:
            print(f"{'':22s} blocks / python: {factors['auto'] / factors['python']:.1f}x faster", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
