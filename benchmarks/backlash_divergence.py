"""Why the compiled and the Python gear-backlash plants part in backlash_3s: an experiment.

Runs the compensated run of backlash_3s (VDC with the adaptive backlash inverse, true gear
gap) for ``--seconds`` with (a) the Python plant, (b) the compiled plant, (c) the Python
plant with the initial lift angle moved by one ulp (5.6e-17 rad), and prints for each pair against (a):
the first tick where the plant states differ at all, the largest state difference before
the controller's sensors differ, the first tick where a sensor value (encoder count,
pressure) differs, and the largest joint difference afterwards.

    python benchmarks/backlash_divergence.py --seconds 9
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def _run(plant, seconds: float, q0_shift: float = 0.0):
    from vdc_compose.sim.backlash_cycles import backlash_reference
    from vdc_compose.sim.closed_loop import run
    from vdc_compose.sim.closed_loop import vdc_loop as _vdc
    from vdc_compose.variant import load_variant

    variant = load_variant(REPO / "variants" / "hiab033_backlash.yaml")
    loop = _vdc(REPO / "generated" / "hiab033_backlash", variant, adapt=False)
    reference, _, _, q0 = backlash_reference(3.0, 4)
    q0 = q0.copy()
    q0[1] = np.nextafter(q0[1], 1.0) if q0_shift else q0[1]  # lift 0.3 rad + 1 ulp (5.6e-17 rad)
    sensed, states = [], []
    step = plant.step

    def recording_step(state, command, period):
        states.append(state.copy())
        return step(state, command, period)

    plant.step = recording_step

    def controller(q, dq, p, *refs):
        sensed.append(np.concatenate([q, dq, p]))
        return loop(q, dq, p, *refs)

    trace = run(plant, controller, reference, seconds, q0, seed=1)
    return trace, np.array(sensed), np.array(states)


def main(argv: list[str] | None = None) -> int:
    from vdc_compose.sim.compiled_plant import make_arm_plant
    from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS
    from vdc_compose.sim.plant import PlantOptions
    from vdc_compose.variant import load_variant

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=9.0)
    args = parser.parse_args(argv)
    variant = load_variant(REPO / "variants" / "hiab033_backlash.yaml")
    options = PlantOptions(substeps=BACKLASH_SUBSTEPS)
    runs = {}
    for name, kind, shift in (("python", "python", 0.0), ("compiled", "compiled", 0.0), ("python+1ulp", "python", 1.0)):
        plant = make_arm_plant(variant, options, kind, "gear_backlash", deflections=[])
        runs[name] = _run(plant, args.seconds, shift)
    ref_trace, ref_sensed, ref_states = runs["python"]
    t = ref_trace.time
    print(f"backlash_3s, compensated run, first {args.seconds:g} s, against the Python plant:")
    for name in ("compiled", "python+1ulp"):
        trace, sensed, states = runs[name]
        state_diff = np.abs(states - ref_states).max(axis=1)
        sensor_diff = np.abs(sensed - ref_sensed).max(axis=1)
        first_state = np.flatnonzero(state_diff > 0)
        first_sensor = np.flatnonzero(sensor_diff > 0)
        k_state = first_state[0] if first_state.size else None
        k_sensor = first_sensor[0] if first_sensor.size else len(t)
        joints = np.abs(trace.q - ref_trace.q).max(axis=1)
        before = joints[:k_sensor].max() if k_sensor else 0.0
        print(f"  {name}:")
        print(f"    states first differ at t = {t[k_state]:.3f} s" if k_state is not None else "    states identical")
        print(f"    largest joint difference while the sensors agree: {before:.3g} rad")
        if k_sensor < len(t):
            channel = int(np.argmax(np.abs(sensed[k_sensor] - ref_sensed[k_sensor])))
            print(f"    sensors first differ at t = {t[k_sensor]:.3f} s (channel {channel}, "
                  f"by {sensor_diff[k_sensor]:.3g})")  # fmt: skip
            print(f"    largest joint difference after: {joints[k_sensor:].max():.3g} rad "
                  f"(at t = {t[k_sensor + int(np.argmax(joints[k_sensor:]))]:.3f} s)")  # fmt: skip
        else:
            print("    sensors identical")
        n = trace.q.shape[1]
        encoders = np.flatnonzero(np.abs(sensed[:, :n] - ref_sensed[:, :n]).max(axis=1) > 0)
        if encoders.size:
            k = encoders[0]
            print(f"    first encoder count that differs: t = {t[k]:.3f} s (joint difference then "
                  f"{joints[k]:.3g} rad); largest joint difference after: {joints[k:].max():.3g} rad")  # fmt: skip
        for name_, column in zip(trace.joint_names, range(n)):
            worst = np.abs(trace.q[:, column] - ref_trace.q[:, column]).max()
            print(f"    {name_}: largest joint difference over the run {worst:.3g} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
