"""The safe state does not latch: a parameter set live to an absurd value for a while and
then restored leaves the step where a fresh init would be (issue 11, item 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import VARIANTS
from fuzz.harness import operating_point, tcp_at

ABSURD, ABSURD_TICKS = 1e300, 20
SETTLE = 50  # ticks after the restore within which the safe state has ended
# Outputs match a fresh run within TOLERANCE (relative) after RUN ticks: a restart gives
# the fresh state at once; a filter state that stayed in range settles with its pole
# (derivative_filter = 0.951 per tick: 0.951^1000 ~ 1e-22).
RUN, TOLERANCE = 1000, 1e-9
CASES = [
    ("hiab033_backlash", "references.backlash_slew_lower"),
    ("hiab033_wrist", "wrist_roll_actuator.gear_ratio"),
    ("hiab033_grapple", "grapple_link1.theta_lower"),
]


@pytest.fixture(scope="module")
def folders(composed_variants):
    return {name: composed_variants[name] for name in {v for v, _ in CASES}}


def inputs_at_rest(controller):
    """Sensors and references at the fuzz harness's operating point (mid range, at rest)."""
    from vdc_compose.variant import load_variant

    manifest = controller.manifest
    point = operating_point(manifest, load_variant(VARIANTS / f"{manifest['variant']}.yaml"))
    tcp = tcp_at(controller.folder, manifest, point)
    values = {}
    for sig, (nominal, _) in zip(manifest["inputs"], point):
        name = sig["name"]
        values[name] = tcp["x." + name.split(".", 1)[1]] if name.startswith("x_d.tcp.") else nominal
    sensors = {n: values[n] for n in controller.sensor_names}
    references = {n: values[n] for n in controller.reference_names}
    for name in references:  # a small step so that the law acts
        if name.startswith("q_d."):
            references[name] += 0.02
    return sensors, references


def adapting_defaults(controller):
    """The default parameters with every adaptation group switched on (as the fuzz harness's
    setup byte does): the estimates are state that a bad tick can corrupt."""
    controller.params = controller.default_params()
    for p in controller.manifest["parameters"]:
        if p["field"].endswith("_adapt"):
            controller.set_param(p["name"], 1.0)


def absurd_then_restored(controller, name: str, k: int | None, sensors, references, after: int):
    """Outputs of ``after`` ticks following 20 ticks with ``name`` (element ``k``) live at 1e300."""
    adapting_defaults(controller)
    assert controller.reset() == 0
    for _ in range(30):
        controller.step(sensors, references)
    good = controller.get_param(name)
    bad = np.array(good, dtype=float, copy=True) if isinstance(good, np.ndarray) else ABSURD
    if isinstance(good, np.ndarray):
        bad[k if k is not None else slice(None)] = ABSURD
    controller.set_param(name, bad)
    for _ in range(ABSURD_TICKS):
        controller.step(sensors, references)
    controller.set_param(name, good)
    return [controller.step(sensors, references) for _ in range(after)]


def fresh_run(controller, sensors, references, ticks: int):
    adapting_defaults(controller)
    assert controller.reset() == 0
    return [controller.step(sensors, references) for _ in range(ticks)]


def safe_mask(controller) -> int:
    return sum(1 << b["bit"] for b in controller.manifest["status_bits"] if b["safe_state"])


def settled_mismatch(run, fresh, names) -> str | None:
    last, ref = run[-1], fresh[-1]
    if last["status"] != ref["status"]:
        return f"status {last['status']} vs fresh {ref['status']}"
    for n in names:
        if not math.isclose(last[n], ref[n], rel_tol=TOLERANCE, abs_tol=1e-12):
            return f"{n} = {last[n]!r} vs fresh {ref[n]!r}"
    return None


@pytest.mark.parametrize(("variant", "name"), CASES)
def test_step_recovers_after_absurd_live_parameter(folders, variant, name):
    from vdc_compose import Controller

    controller = Controller(folders[variant])
    sensors, references = inputs_at_rest(controller)
    fresh = fresh_run(controller, sensors, references, RUN)
    run = absurd_then_restored(controller, name, None, sensors, references, RUN)
    safe = safe_mask(controller)
    assert all(out["status"] & safe == 0 for out in run[SETTLE:]), [out["status"] for out in run[: SETTLE + 5]]
    assert settled_mismatch(run, fresh, controller.output_names) is None, settled_mismatch(
        run, fresh, controller.output_names
    )


@pytest.mark.slow  # ~40 s: 1050 ticks for each of the variant's parameter elements
def test_every_parameter_element_of_the_backlash_variant_recovers(folders):
    """Property over every element: 20 ticks at 1e300, restore, and within SETTLE ticks the
    status and the outputs are those of a fresh run."""
    from vdc_compose import Controller

    controller = Controller(folders["hiab033_backlash"])
    sensors, references = inputs_at_rest(controller)
    fresh = fresh_run(controller, sensors, references, RUN)
    safe = safe_mask(controller)
    latched = []
    for p in controller.manifest["parameters"]:
        for k in range(p["size"]):
            run = absurd_then_restored(controller, p["name"], k if p["size"] > 1 else None, sensors, references,
                                       RUN)  # fmt: skip
            if any(out["status"] & safe for out in run[SETTLE:]):
                latched.append(f"{p['name']}[{k}]: safe state {SETTLE} ticks after the restore")
            problem = settled_mismatch(run, fresh, controller.output_names)
            if problem:
                latched.append(f"{p['name']}[{k}]: {problem}")
    controller.params = controller.default_params()
    controller.reset()
    assert not latched, "\n".join(latched[:20]) + f"\n({len(latched)} elements)"
