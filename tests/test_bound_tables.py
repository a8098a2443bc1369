"""The kernels' pointer tables live in the state and are rebuilt when the state or the
parameters move (templates/controller.c.j2, bind_tables; docs/plc.md section 5)."""

from __future__ import annotations

import ctypes

import pytest
from test_state_recovery import inputs_at_rest


@pytest.fixture(scope="module")
def controller(arm_generated):
    from vdc_compose import Controller

    return Controller(arm_generated)


def run(controller, sensors, references, ticks: int) -> list[dict]:
    """``ticks`` steps with a reference that moves on every tick (so that stale buffers show)."""
    moving = [n for n in references if n.startswith("q_d.")]
    out = []
    for _ in range(ticks):
        for n in moving:
            references[n] += 1e-3
        out.append(controller.step(sensors, references))
    return out


def test_a_copied_state_steps_like_the_original(controller):
    sensors, references = inputs_at_rest(controller)
    controller.params = controller.default_params()
    assert controller.reset() == 0
    run(controller, sensors, references, 5)
    original = controller._state
    size = len(original)
    copy = ctypes.create_string_buffer(size)
    ctypes.memmove(copy, original, size)
    saved = dict(references)
    expected = run(controller, sensors, references, 5)
    ctypes.memmove(original, b"\xff" * size, size)  # the tables of the copy point here: they must be rebuilt
    controller._state = copy
    try:
        assert run(controller, sensors, saved, 5) == expected
    finally:
        controller._state = original


def test_another_params_struct_takes_effect_at_once(controller):
    """Stepping with a second params struct (another address) equals changing the first in
    place: the tables follow the struct the step is given."""
    outputs = []
    for swap in (True, False):
        sensors, references = inputs_at_rest(controller)
        first = controller.default_params()
        controller.params = first
        assert controller.reset() == 0
        run(controller, sensors, references, 3)
        if swap:
            controller.params = controller.default_params()
        controller.params.lift_cylinder.force_gain *= 3
        controller.params.lift_boom.velocity_gain[2] *= 2
        outputs.append(run(controller, sensors, references, 2))
    assert outputs[0] == outputs[1]


def test_switching_adaptation_on_restarts_from_the_nominal_value(controller):
    """Off for a while (the estimate is not touched), then on: the first adapted value is
    the one a run adapting from init gives, from the nominal value current at that tick."""
    sensors, references = inputs_at_rest(controller)
    names = [n for n in controller.output_names if n.startswith("theta_hat.lift_boom.")]
    controller.params = controller.default_params()
    controller.set_param("lift_boom.theta_adapt", 1.0)
    assert controller.reset() == 0
    adapted = run(controller, sensors, references, 20)[-1]
    controller.set_param("lift_boom.theta_adapt", 0.0)
    off = run(controller, sensors, references, 5)[-1]
    nominal = controller.get_param("lift_boom.theta")
    assert [off[n] for n in names] == list(nominal)  # off: the outputs show the nominal value
    assert [adapted[n] for n in names] != list(nominal)
    controller.set_param("lift_boom.theta_adapt", 1.0)
    first_on = controller.step(sensors, references)
    fresh = controller.default_params()
    fresh.lift_boom.theta_adapt = 1.0
    controller.params = fresh
    assert controller.reset() == 0
    first_fresh = controller.step(sensors, references)
    assert [first_on[n] for n in names] == pytest.approx([first_fresh[n] for n in names], rel=1e-12, abs=1e-15)
