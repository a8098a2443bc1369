"""Shared fixtures: the flagship variant composed once per session into a temp folder."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
VARIANTS = REPO / "variants"
FLAGSHIP = VARIANTS / "hiab033_arm.yaml"


@pytest.fixture(scope="session", autouse=True)
def _private_build_cache(tmp_path_factory):
    """Compiled libraries go to a per-session cache, never the user's."""
    os.environ["VDC_COMPOSE_CACHE"] = str(tmp_path_factory.mktemp("vdc-cache"))


@pytest.fixture(scope="session")
def arm_variant():
    from vdc_compose.variant import load_variant

    return load_variant(FLAGSHIP)


@pytest.fixture(scope="session")
def arm_derivation():
    from vdc_compose.pipeline import derive_variant

    return derive_variant(FLAGSHIP)


@pytest.fixture(scope="session")
def arm_generated(tmp_path_factory) -> Path:
    """``<tmp>/hiab033_arm``: the flagship variant composed by the library."""
    from vdc_compose.pipeline import compose

    out = tmp_path_factory.mktemp("generated")
    return compose(FLAGSHIP, out).target


@pytest.fixture(scope="session")
def arm_controller(arm_generated):
    from vdc_compose import Controller

    return Controller(arm_generated)


SHIPPED = sorted(VARIANTS.glob("*.yaml"))


@pytest.fixture(scope="session")
def composed_variants(tmp_path_factory) -> dict[str, Path]:
    """Every shipped variant composed once: name -> generated folder."""
    from vdc_compose.pipeline import compose

    out = tmp_path_factory.mktemp("all-generated")
    return {path.stem: compose(path, out).target for path in SHIPPED}
