"""Scenarios: the generated VDC controller and a baseline side by side on one plant.

Each scenario returns named runs (traces) and metrics ``{name: value}`` as documented in
the README. Metrics compare runs of the same reference on the same plant.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vdc_compose.sim.closed_loop import ProportionalController, Trace, VdcLoopController, run
from vdc_compose.sim.plant import ArmPlant, PlantOptions
from vdc_compose.sim.trajectories import PointToPoint
from vdc_compose.variant.schema import Variant

# Plant parameters off by 0.9-1.1x against the controller's model (the robustness tests
# of the XS 031 study, HYDRAULIC_CRANE_PARAMETERS.md): heavier, less friction, a faster
# valve, a softer oil.
MISMATCH = PlantOptions(mass_scale=1.1, friction_scale=0.9, valve_scale=1.05, bulk_modulus_scale=0.95)


@dataclass
class ScenarioResult:
    scenario: str
    variant: str
    runs: dict[str, Trace] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Scenario:
    name: str
    variant: str  # the variant it is written for
    description: str
    run: Callable[..., ScenarioResult]


def rmse_deg(trace: Trace) -> np.ndarray:
    error = trace.q_d - trace.q
    return np.degrees(np.sqrt(np.mean(error**2, axis=0)))


def _vdc(generated: Path, variant: Variant, adapt: bool):
    from vdc_compose import Controller

    controller = Controller(generated)
    if adapt:
        for p in controller.manifest["parameters"]:
            if p["field"].endswith("_adapt"):
                controller.set_param(p["name"], 1.0)
    if controller.reset() != 0:
        raise RuntimeError("the generated controller refused its parameters")
    hyd = variant.hydraulics
    return VdcLoopController(controller, [link.joint.name for link in variant.links],
                             [a.name for a in variant.actuators], hyd.supply_pressure, hyd.tank_pressure)  # fmt: skip


def arm_tracking(generated: Path, variant: Variant, progress=None, duration: float = 9.0) -> ScenarioResult:
    """Multi-joint quintic moves out and back; VDC vs joint P control, plus VDC on a plant
    off by 0.9-1.1x with adaptation on and off."""
    q0 = np.array([0.0, 0.3, -1.2])
    q1 = np.array([0.4, 0.7, -0.7])
    reference = PointToPoint.through([q0, q1, q0], [(1.0, 4.0), (5.0, 8.0)])
    joints = [link.joint.name for link in variant.links]
    actuator_joint = [joints.index(a.joint) for a in variant.actuators]
    # Baseline gains: the best of a sweep of k_p in {2, 4, 5, 6, 8, 10, 12, 15, 20, 40} per
    # joint on the nominal plant (lowest RMSE without a limit cycle at rest).
    baseline = ProportionalController([5.0, 10.0, 12.0], actuator_joint)
    nominal = PlantOptions()
    runs = {
        "vdc": (ArmPlant(variant, nominal), _vdc(generated, variant, adapt=False)),
        "baseline": (ArmPlant(variant, nominal), baseline),
        "vdc_mismatch": (ArmPlant(variant, MISMATCH), _vdc(generated, variant, adapt=False)),
        "vdc_mismatch_adapt": (ArmPlant(variant, MISMATCH), _vdc(generated, variant, adapt=True)),
    }
    result = ScenarioResult("arm_tracking", variant.name)
    for i, (name, (plant, controller)) in enumerate(runs.items()):
        def report(t, i=i):
            if progress:
                progress((i * duration + t) / (len(runs) * duration))

        result.runs[name] = run(plant, controller, reference, duration, q0, seed=1 + i, progress=report)
    for name, trace in result.runs.items():
        for joint, value in zip(joints, rmse_deg(trace)):
            result.metrics[f"rmse_deg.{name}.{joint}"] = float(value)
    for joint in joints:
        ratio = result.metrics[f"rmse_deg.vdc.{joint}"] / result.metrics[f"rmse_deg.baseline.{joint}"]
        result.metrics[f"ratio.vdc_over_baseline.{joint}"] = float(ratio)
    return result


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("arm_tracking", "hiab033_arm", arm_tracking.__doc__.split("\n")[0], arm_tracking),
    )
}
