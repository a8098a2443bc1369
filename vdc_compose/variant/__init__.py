"""Variant description: pydantic schema and the YAML loader with includes and located errors."""

from vdc_compose.variant.loader import VariantError, load_variant
from vdc_compose.variant.schema import Variant

__all__ = ["Variant", "VariantError", "load_variant"]
