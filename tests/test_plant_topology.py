"""One compiled plant library per topology, the physical parameters as run-time inputs.

Compiled against the Python reference plant on every shipped scenario's plant (arm,
telescope, grapple, wrist, motor slew, platform, gear backlash, HSEA in free space and at
the stiff and the soft wall), per-step derivatives and the state after 200 periods of an
open-loop valve excitation. Tolerances, and why: both sides evaluate the same equations in
double precision and differ only in operation order (ABA vs RNEA + Cholesky, CasADi's
common subexpressions): about 1e-16 times the mass matrix's condition number (measured
2e-19 relative on the arm, platform and gear derivatives at rest, 3e-14 worst on the
grapple in tests/test_compiled_plant.py). The bounds (1e-9 on derivatives per block; 1e-10
rad, 1e-8 rad/s, 1e-9 relative on pressures after 200 periods, as test_compiled_plant.py)
stay far below any modelling term (dropping the leakage changes a rate by > 1e-6
relative). The excitation moves every joint from the first period: a joint that starts
at rest in the friction's zero-speed band (tanh over 2 mm/s) amplifies a rounding
difference of 1e-13 to 1e-6 m within 60 periods, with the old baked plant exactly as
with this one (the telescope, measured), which says nothing about the plant's equations.

Two samples of one topology with other masses, pressures, friction and options share one
library (same path, no compile, no CasADi graph) and each matches its own Python plant; a
changed topology (substeps, a joint's axis, another actuator) gets another library.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from conftest import VARIANTS  # noqa: E402

from vdc_compose.sim import compiled_plant  # noqa: E402
from vdc_compose.sim.compiled_plant import CompiledMixin, make_arm_plant  # noqa: E402
from vdc_compose.sim.gear_backlash import BACKLASH_SUBSTEPS  # noqa: E402
from vdc_compose.sim.hsea_plant import SOFT, STIFF, HseaPlantOptions  # noqa: E402
from vdc_compose.sim.plant import PayloadMount, PlantOptions  # noqa: E402
from vdc_compose.variant import load_variant  # noqa: E402

DERIVATIVE_RTOL = 1e-9
PERIODS = 200

# the wrist scenarios' gear gaps (scenarios/wrist_*.yaml): (joint, gap, stiffness, damping, drive inertia)
WRIST_GAPS = PlantOptions(substeps=BACKLASH_SUBSTEPS, backlash_joints=tuple(
    (j, 0.0027, 1.5e6, 245.0, 0.25) for j in ("wrist_roll", "wrist_pitch", "wrist_rotate")))  # fmt: skip
# every shipped scenario's plant: (variant, plant model, options, fields)
SHIPPED = {
    "arm_tracking": ("hiab033_arm", "arm", PlantOptions(), {}),
    "arm_mismatch": (
        "hiab033_arm",
        "arm",
        PlantOptions(mass_scale=1.1, friction_scale=0.9, valve_scale=1.05, bulk_modulus_scale=0.95),
        {},
    ),  # fmt: skip
    "telescope": ("hiab033_telescope", "arm", PlantOptions(), {}),
    "anti_sway": ("hiab033_grapple", "arm", PlantOptions(), {}),
    "wrist": ("hiab033_wrist", "arm", PlantOptions(), {}),
    "wrist_gaps": ("hiab033_wrist", "gear_backlash", WRIST_GAPS, {"deflections": []}),
    "motor_slew": ("hiab033_motor_slew", "arm", PlantOptions(), {}),
    "floating_base_waves": ("hiab033_floating", "platform", PlantOptions(), {}),
    "backlash": ("hiab033_backlash", "gear_backlash", PlantOptions(substeps=BACKLASH_SUBSTEPS), {"deflections": []}),
    "hsea_free": ("hsea_1dof", "hsea", HseaPlantOptions(), {}),
    "hsea_stiff_contact": ("hsea_1dof", "hsea", HseaPlantOptions(contact=STIFF), {}),
    "hsea_soft_contact": ("hsea_1dof", "hsea", HseaPlantOptions(contact=SOFT), {}),
    # carrying its 150 kg (set after construction: the payload is a run-time parameter)
    "payload_pickup": (
        "hiab033_arm",
        "arm",
        PlantOptions(),
        {"payload_mount": PayloadMount("tilt_boom", (1.6, 0.0, 0.0))},
    ),
}


def _variant(name: str):
    return load_variant(VARIANTS / f"{name}.yaml")


@pytest.fixture(scope="module", params=sorted(SHIPPED))
def pair(request):
    name, model, options, fields = SHIPPED[request.param]
    variant = _variant(name)
    python = make_arm_plant(variant, options, "python", model, **fields)
    compiled = make_arm_plant(variant, options, "compiled", model, **fields)
    assert isinstance(compiled, CompiledMixin)
    if "payload_mount" in fields:
        python.set_payload(150.0)
        compiled.set_payload(150.0)
    return model, python, compiled


def _random_arm_state(plant, rng):
    links = plant.variant.links
    q = rng.uniform([link.joint.limits.lower for link in links], [link.joint.limits.upper for link in links])
    state = [*q, *rng.uniform(-0.5, 0.5, plant.n)]
    for _ in plant.actuators:
        state += [rng.uniform(plant.tank, plant.supply), rng.uniform(plant.tank, plant.supply),
                  rng.uniform(-1.2, 1.2), rng.uniform(-50.0, 50.0)]  # fmt: skip
    for k in getattr(plant, "racks", {}):
        j = plant.actuators[k].joint_index
        state += [q[j] + rng.uniform(-3e-3, 3e-3), state[plant.n + j] + rng.uniform(-0.05, 0.05)]
    return np.array(state), rng.uniform(-1.5, 1.5, len(plant.actuators))


def _random_hsea_state(plant, rng):
    x_l = rng.uniform(0.05, 0.35)  # free space and into the wall at 0.30 m
    x_c = plant.actuator.offset + x_l + rng.uniform(-0.01, 0.01)  # both sides of the pretension kink
    state = np.array([x_l, rng.uniform(-0.3, 0.3), x_c, rng.uniform(-0.3, 0.3), rng.uniform(plant.tank, plant.supply),
                      rng.uniform(plant.tank, plant.supply), rng.uniform(-1.2, 1.2), rng.uniform(-50, 50)])  # fmt: skip
    return state, float(rng.uniform(-1.5, 1.5))


def _blocks(model: str, plant, size: int) -> list[slice]:
    if model == "hsea":
        return [slice(i, i + 1) for i in range(size)]
    n = plant.n
    return [slice(0, n), slice(n, 2 * n)] + [slice(i, i + 1) for i in range(2 * n, size)]


def _relative(expected, actual, blocks) -> float:
    worst = 0.0
    for block in blocks:
        scale = np.abs(expected[block]).max()
        worst = max(worst, np.abs(expected[block] - actual[block]).max() / (scale if scale > 0 else 1.0))
    return worst


def test_derivatives_match_the_python_plant(pair):
    model, python, compiled = pair
    rng = np.random.default_rng(21)
    worst = 0.0
    for _ in range(100):
        state, command = (_random_hsea_state if model == "hsea" else _random_arm_state)(python, rng)
        if model == "platform":
            python.time = compiled.time = rng.uniform(0.0, 10.0)
        expected = python.derivatives(state, command)
        worst = max(
            worst, _relative(expected, compiled.derivatives(state, command), _blocks(model, python, state.size))
        )
    assert worst <= DERIVATIVE_RTOL


def _excitation(t: float, m: int) -> np.ndarray:
    return np.resize(
        [0.3 * math.sin(2 * math.pi * t), 0.2 * math.sin(3 * t), -0.2 * math.sin(5 * t), 0.25 * math.cos(4 * t)], m
    )  # fmt: skip (the 4th moves at once: no stick-slip start)


def _start(model: str, plant):
    if model == "hsea":
        return plant.initial_state(0.29)  # 1 cm before the wall: the excitation pushes into it
    links = plant.variant.links
    q0 = np.clip(np.resize([0.0, 0.3, -1.2, 0.1], plant.n), [link.joint.limits.lower for link in links],
                 [link.joint.limits.upper for link in links])  # fmt: skip
    return plant.initial_state(q0)


def test_state_after_periods_matches_the_python_plant(pair):
    model, python, compiled = pair
    python.time = compiled.time = 0.0
    a = b = _start(model, python)
    for k in range(PERIODS):
        if model == "hsea":
            u = 0.4 * math.sin(2 * math.pi * 3 * k * 1e-3) + 0.2
            a, b = python.step(a, u, 1e-3), compiled.step(b, u, 1e-3)
        else:
            u = _excitation(k * 1e-3, len(python.actuators))
            a, b = python.step(a, u, 1e-3), compiled.step(b, u, 1e-3)
    start = _start(model, python)
    assert np.abs(a - start).max() > 1e-4  # it moved
    if model == "hsea":
        assert np.abs(a[:4] - b[:4]).max() <= 1e-10
        assert np.abs((a[4:6] - b[4:6]) / a[4:6]).max() <= 1e-9
        return
    n = python.n
    assert np.abs(a[:n] - b[:n]).max() <= 1e-10
    assert np.abs(a[n : 2 * n] - b[n : 2 * n]).max() <= 1e-8
    pressures = np.r_[2 * n : 2 * n + 4 * len(python.actuators)].reshape(-1, 4)[:, :2].ravel()
    assert np.abs((a[pressures] - b[pressures]) / a[pressures]).max() <= 1e-9
    if model == "gear_backlash":
        assert np.abs(a[2 * n + 4 * len(python.actuators) :] - b[2 * n + 4 * len(python.actuators) :]).max() <= 1e-8


def _sample(variant, mass: float, pressure: float, friction: float):
    """The variant with another lift-boom mass, supply pressure and slew Coulomb friction."""
    data = variant.model_dump(mode="python", warnings=False)
    from vdc_compose.variant.format import Variant

    for link in data["links"]:
        if link["name"] == "lift_boom":
            link["inertial"]["mass"] = mass
    data["hydraulics"]["supply_pressure"] = pressure
    data["actuators"][0]["cylinder"]["friction"]["coulomb_positive"] = friction
    return Variant.model_validate(data)


def test_two_samples_of_a_topology_share_one_library(monkeypatch):
    """The second sample loads the first one's library: same path, no compile, no CasADi
    graph (the generator is never called), in well under 0.5 s; each matches its Python plant."""
    base = _variant("hiab033_arm")
    first = make_arm_plant(_sample(base, 330.0, 19.0e6, 800.0), PlantOptions(mass_scale=1.05), "compiled")
    compiles = compiled_plant.COMPILES["count"]

    def no_graph(self):
        raise AssertionError("the second sample rebuilt the CasADi graph")

    monkeypatch.setattr(CompiledMixin, "_generate_source", no_graph)
    variant = _sample(base, 410.0, 21.5e6, 1100.0)
    start = time.perf_counter()
    second = make_arm_plant(variant, PlantOptions(friction_scale=0.8, stribeck_ratio=1.5), "compiled")
    elapsed = time.perf_counter() - start
    assert second.library_path == first.library_path and second.topology_key == first.topology_key
    assert compiled_plant.COMPILES["count"] == compiles
    assert elapsed < 0.5
    assert not np.array_equal(first.parameters, second.parameters)
    for plant, options in ((first, PlantOptions(mass_scale=1.05)),
                           (second, PlantOptions(friction_scale=0.8, stribeck_ratio=1.5))):  # fmt: skip
        python = make_arm_plant(plant.variant, options, "python")
        a = b = python.initial_state([0.0, 0.3, -1.2])
        for k in range(100):
            a, b = python.step(a, _excitation(k * 1e-3, 3), 1e-3), plant.step(b, _excitation(k * 1e-3, 3), 1e-3)
        assert np.abs(a[:3] - b[:3]).max() <= 1e-10
        assert np.abs((a[6::4] - b[6::4]) / a[6::4]).max() <= 1e-9
    # and the samples differ: the parameters reach the C
    s1 = s2 = first.initial_state([0.0, 0.3, -1.2])
    for k in range(100):
        s1, s2 = first.step(s1, _excitation(k * 1e-3, 3), 1e-3), second.step(s2, _excitation(k * 1e-3, 3), 1e-3)
    assert np.abs(s1[:3] - s2[:3]).max() > 1e-5


def test_hsea_contacts_share_a_library_and_free_space_is_another_topology():
    variant = _variant("hsea_1dof")
    stiff = make_arm_plant(variant, HseaPlantOptions(contact=STIFF), "compiled", "hsea")
    soft = make_arm_plant(variant, HseaPlantOptions(contact=SOFT, rail_coulomb=35.0), "compiled", "hsea")
    free = make_arm_plant(variant, HseaPlantOptions(), "compiled", "hsea")
    assert stiff.library_path == soft.library_path
    assert free.library_path != stiff.library_path  # no wall: no contact term in the C


def test_a_changed_topology_gets_another_library():
    base = _variant("hiab033_arm")
    nominal = make_arm_plant(base, PlantOptions(), "compiled")
    substeps = make_arm_plant(base, PlantOptions(substeps=12), "compiled")
    data = base.model_dump(mode="python", warnings=False)
    from vdc_compose.variant.format import Variant

    data["links"][2]["joint"]["axis"] = [0.0, 0.0, 1.0] if list(data["links"][2]["joint"]["axis"]) != [0.0, 0.0, 1.0] \
        else [0.0, 1.0, 0.0]  # fmt: skip
    turned = make_arm_plant(Variant.model_validate(data), PlantOptions(), "compiled")
    telescope = make_arm_plant(_variant("hiab033_telescope"), PlantOptions(), "compiled")
    paths = {nominal.library_path, substeps.library_path, turned.library_path, telescope.library_path}
    assert len(paths) == 4


def test_a_non_finite_parameter_is_refused(arm_variant):
    with pytest.raises(compiled_plant.PlantBuildError, match="options.end_stop_stiffness is inf.*--plant python"):
        make_arm_plant(arm_variant, PlantOptions(end_stop_stiffness=math.inf), "compiled")


@pytest.mark.slow
def test_simulate_without_a_working_compiler_exits_1_naming_the_python_plant(tmp_path):
    """The command line: a clean message (no traceback), exit 1, nothing written."""
    import os
    import subprocess
    import sys

    from conftest import FLAGSHIP, REPO

    env = {**os.environ, "CC": "false", "VDC_COMPOSE_CACHE": str(tmp_path / "cache")}
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "simulate", str(FLAGSHIP), "--scenario",
                             "arm_tracking", "-o", str(tmp_path / "out")], cwd=REPO, env=env, capture_output=True,
                            text=True, timeout=600)  # fmt: skip
    flat = " ".join(result.stderr.replace("│", " ").split())
    assert result.returncode == 1, result.stderr
    assert "--plant python" in flat and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()
