"""Which implementation of the plant scenarios integrate, and the one call that builds it."""

from __future__ import annotations

from contextvars import ContextVar

from vdc_compose.sim.plant import ArmPlant, PlantOptions
from vdc_compose.variant.format import Variant

# "compiled" (the same equations as C, sim/compiled_plant.py; falls back to Python for a
# variant it cannot compile), "python", or "auto" (compiled for the arm and the platform,
# Python for the gear gap; the reasons in compiled_plant.PLANTS). Set by ``simulate --plant``.
PLANT_KIND: ContextVar[str] = ContextVar("plant_kind", default="auto")


def arm_plant(variant: Variant, options: PlantOptions, model: str = "arm", **fields) -> ArmPlant:
    """The plant ``model`` (arm, platform, gear_backlash), compiled or Python by ``PLANT_KIND``."""
    from vdc_compose.sim.compiled_plant import make_arm_plant

    return make_arm_plant(variant, options, PLANT_KIND.get(), model, **fields)
