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
def composed_variants() -> dict[str, Path]:
    """Every shipped variant's committed folder: name -> ``generated/<name>``.

    tests/test_compose.py composes every shipped variant afresh and requires these folders
    to be byte-identical to it, so a test reading them reads what compose writes today;
    composing all of them again in each worker cost about a minute of the default run.
    The tests only read the folders (libraries are built from a private copy)."""
    folders = {path.stem: REPO / "generated" / path.stem for path in SHIPPED}
    missing = [name for name, folder in folders.items() if not (folder / "manifest.json").is_file()]
    assert not missing, f"generated/ lacks {missing}: run `vdc-compose compose variants/<name>.yaml`"
    return folders


def tcp_kernel_arguments(derivation, given: dict):
    """The TCP reference kernel and its arguments: ``given`` by input name, joint
    placements from the links' defaults, the rest from the reference law's defaults."""
    import numpy as np

    f = next(k.function for k in derivation.subsystem("references").kernels if k.function.name().endswith("_tcp"))
    owner = {link.joint.name: link.name for link in derivation.sog.variant.links}
    params = {(m.name, p.name): np.array(p.default) for m in derivation.subsystems for p in m.params}
    args = []
    for i in range(f.n_in()):
        name = f.name_in(i)
        if name in given:
            args.append(given[name])
        elif name.startswith(("origin_rotation_", "origin_translation_")):
            field = "origin_rotation" if name.startswith("origin_rotation_") else "origin_translation"
            joint = name[len(field) + 1 :]
            args.append(params[(owner[joint], field)])
        elif name in ("tool_rotation", "tool_translation"):
            tool = derivation.sog.variant.tool.name
            args.append(params[(tool, "origin_" + name.split("_", 1)[1])])
        elif name == "gravity":
            args.append(params[(derivation.sog.variant.base.name, "gravity")])
        else:
            args.append(params[("references", name)])
    return f, args


def tcp_of_joint(variant, q, joint: str):
    """TCP position from Pinocchio's forward kinematics of the URDF export (base frame)."""
    import numpy as np
    import pinocchio as pin

    from vdc_compose.urdf import to_urdf

    model = pin.buildModelFromXML(to_urdf(variant))
    data = model.createData()
    qq = np.zeros(model.nq)
    for link, value in zip(variant.links, q):
        qq[model.joints[model.getJointId(link.joint.name)].idx_q] = value
    pin.forwardKinematics(model, data, qq)
    return data.oMi[model.getJointId(joint)].act(np.array(variant.reference.tcp_offset))


def run_shipped_scenario(name: str, variant, generated, duration_s: float | None = None, **run_options):
    """A shipped scenario file run on ``variant`` (optionally cut to ``duration_s``)."""
    from vdc_compose.scenario import load_scenario, shipped_scenarios
    from vdc_compose.sim.scenario_run import run_scenario

    scenario = load_scenario(shipped_scenarios()[name])
    if duration_s is not None:
        scenario = scenario.model_copy(update={"duration_s": duration_s})
    return run_scenario(scenario, variant, generated, **run_options)
