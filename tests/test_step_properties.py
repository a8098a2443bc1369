"""Property-based tests of the generated step through the Python wrapper (hypothesis)."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=64)
PLAUSIBLE = st.floats(min_value=-50.0, max_value=50.0)
PRESSURE = st.floats(min_value=-5e6, max_value=30e6)


def inputs_strategy(controller, values):
    names = controller.sensor_names + controller.reference_names
    return st.fixed_dictionaries({name: values for name in names})


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_input_gives_finite_bounded_commands(arm_controller, data):
    values = data.draw(inputs_strategy(arm_controller, ANY_FLOAT))
    sensors = {n: values[n] for n in arm_controller.sensor_names}
    references = {n: values[n] for n in arm_controller.reference_names}
    out = arm_controller.step(sensors, references)
    assert all(math.isfinite(v) for k, v in out.items() if k != "status")
    assert all(-1.0 <= out[k] <= 1.0 for k in out if k.startswith("u."))
    nonfinite = not all(math.isfinite(v) for v in values.values())
    flagged = bool(out["status"] & arm_controller.status_bits["input_nonfinite"])
    assert flagged == nonfinite
    if out["status"] & (arm_controller.status_bits["input_nonfinite"] | arm_controller.status_bits["output_nonfinite"]):
        assert all(out[k] == 0.0 for k in out if k.startswith("u."))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_plausible_inputs_keep_state_usable(arm_controller, data):
    """After any sequence of finite inputs the controller still answers a nominal input."""
    arm_controller.reset()
    for _ in range(5):
        values = data.draw(inputs_strategy(arm_controller, PLAUSIBLE))
        sensors = {n: values[n] for n in arm_controller.sensor_names}
        for name in sensors:
            if name.startswith(("p_a.", "p_b.")):
                sensors[name] = data.draw(PRESSURE)
        sensors["p_s"], sensors["p_t"] = 20e6, 0.0
        out = arm_controller.step(sensors, {n: values[n] for n in arm_controller.reference_names})
        assert all(math.isfinite(v) for k, v in out.items() if k != "status")
    nominal = {n: 8e6 for n in arm_controller.sensor_names}
    nominal.update({"p_s": 20e6, "p_t": 0.0, "q.slew": 0.1, "q.lift": 0.3, "q.tilt": -1.0,
                    "dq.slew": 0.0, "dq.lift": 0.0, "dq.tilt": 0.0})  # fmt: skip
    refs = {n: 0.0 for n in arm_controller.reference_names}
    refs.update({"q_d.slew": 0.1, "q_d.lift": 0.3, "q_d.tilt": -1.0})
    out = arm_controller.step(nominal, refs)
    assert out["status"] & arm_controller.status_bits["input_nonfinite"] == 0
    assert all(math.isfinite(v) for k, v in out.items() if k != "status")
