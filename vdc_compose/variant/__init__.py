"""Variant description: the pydantic format and the YAML loader with includes and located errors.

Names are imported on first use: the format builds its unions from the kind registry, whose
kinds import the parts in ``schema.py`` (importing the loader here would close that circle).
"""

from __future__ import annotations

__all__ = ["Variant", "VariantError", "load_variant"]


def __getattr__(name: str):
    if name == "Variant":
        from vdc_compose.variant.format import Variant

        return Variant
    if name in ("VariantError", "load_variant"):
        from vdc_compose.variant import loader

        return getattr(loader, name)
    raise AttributeError(f"module 'vdc_compose.variant' has no attribute '{name}'")
