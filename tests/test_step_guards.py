"""Status word and guards of the generated step: safe state, clamps, adaptation bounds."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

from vdc_compose.kinds.hydraulic_cylinder import CYLINDER_NAMES, FRICTION_NAMES, VALVE_NAMES
from vdc_compose.symbolic.rigid_body import INERTIAL_PARAMETER_NAMES

ACTUATORS = ("slew_actuator", "lift_cylinder", "tilt_cylinder")
ELEMENTS = {"theta": INERTIAL_PARAMETER_NAMES, "friction": FRICTION_NAMES, "cylinder": CYLINDER_NAMES,
            "valve_coefficients": VALVE_NAMES}  # fmt: skip
JOINTS = {"slew": 0.1, "lift": 0.3, "tilt": -1.0}


def nominal(controller):
    sensors = {n: 8.0e6 for n in controller.sensor_names}
    sensors.update({"p_s": 20.0e6, "p_t": 0.0})
    references = {}
    for joint, q in JOINTS.items():
        sensors.update({f"q.{joint}": q, f"dq.{joint}": 0.0})
        references.update({f"q_d.{joint}": q + 0.01, f"dq_d.{joint}": 0.0, f"ddq_d.{joint}": 0.0})
    return sensors, references


def valves(out):
    return [out[f"u.{a}"] for a in ACTUATORS]


@pytest.fixture
def controller(arm_controller):
    arm_controller.params = arm_controller.default_params()
    arm_controller.reset()
    yield arm_controller
    arm_controller.params = arm_controller.default_params()  # leave the shared instance as found
    arm_controller.reset()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("field", ["q.lift", "dq.slew", "p_a.tilt_cylinder", "p_s", "q_d.tilt"])
def test_nonfinite_input_commands_safe_state_and_recovers(controller, field, bad):
    sensors, references = nominal(controller)
    good = controller.step(sensors, references)
    target = sensors if field in sensors else references
    target[field] = bad
    out = controller.step(sensors, references)
    assert out["status"] & controller.status_bits["input_nonfinite"]
    assert valves(out) == [0.0, 0.0, 0.0]
    assert all(math.isfinite(v) for v in out.values())
    target[field] = good_value = nominal(controller)[0 if field in sensors else 1][field]
    assert math.isfinite(good_value)
    after = controller.step(sensors, references)
    assert after["status"] & controller.status_bits["input_nonfinite"] == 0
    assert all(math.isfinite(v) for v in valves(after))
    assert good["status"] & controller.status_bits["input_nonfinite"] == 0


@pytest.mark.parametrize("pressure", [-1.0e6, 25.0e6, 20.0e6, 0.0])
def test_pressure_outside_or_at_supply_and_tank_is_flagged_and_finite(controller, pressure):
    sensors, references = nominal(controller)
    sensors["p_a.lift_cylinder"] = pressure
    out = controller.step(sensors, references)
    if pressure < 0 or pressure > 20e6:
        assert out["status"] & controller.status_bits["pressure_range"]
    else:  # at a rail the valve-inverse denominator is floored
        assert out["status"] & controller.status_bits["denominator"]
    assert all(math.isfinite(v) and -1 <= v <= 1 for v in valves(out))


@pytest.mark.parametrize("slew", [-3.365, -3.372, 3.372, 10.0])
def test_piston_at_or_past_end_stop_is_flagged(controller, slew):
    sensors, references = nominal(controller)
    sensors["q.slew"] = slew  # rack at x = 0.3035 + 0.09 q, stroke 0.607
    out = controller.step(sensors, references)
    assert out["status"] & controller.status_bits["end_stop"]
    assert all(math.isfinite(v) and -1 <= v <= 1 for v in valves(out))


def test_huge_inputs_stay_finite(controller):
    rng = np.random.default_rng(5)
    names = controller.sensor_names + controller.reference_names
    for _ in range(300):
        sensors, references = nominal(controller)
        for name in rng.choice(names, size=3, replace=False):
            value = float(rng.choice([1e300, -1e300, 1e30, -1e30, 1e-300]))
            (sensors if name in sensors else references)[name] = value
        out = controller.step(sensors, references)
        assert all(math.isfinite(v) for v in out.values())
        assert all(-1 <= v <= 1 for v in valves(out))


def test_step_before_init_commands_safe_state(arm_generated):
    from vdc_compose import Controller

    fresh = Controller(arm_generated)
    ctypes.memset(fresh._state, 0, len(fresh._state))  # as if init was never called
    sensors, references = nominal(fresh)
    out = fresh.step(sensors, references)
    assert out["status"] == fresh.status_bits["not_initialized"]
    assert valves(out) == [0.0, 0.0, 0.0]


def test_init_refuses_nonfinite_parameters(controller):
    controller.set_param("lift_boom.velocity_gain", [5, 5, math.nan, 5, 5, 5])
    assert controller.reset() > 0
    sensors, references = nominal(controller)
    out = controller.step(sensors, references)
    assert out["status"] & controller.status_bits["not_initialized"]
    assert valves(out) == [0.0, 0.0, 0.0]


def test_adaptation_stays_within_projection_bounds(controller):
    """Every adaptation group switched on with a large gain: estimates never leave bounds."""
    groups = []
    for p in controller.manifest["parameters"]:
        if p["field"].endswith("_adapt"):
            group = p["field"][: -len("_adapt")]
            controller.set_param(p["name"], 1.0)
            rate = f"{p['subsystem']}.{group}_rate_dt"
            controller.set_param(rate, np.full(controller.get_param(rate).size, 1e3))
            groups.append((p["subsystem"], group))
    assert len(groups) == 12  # 3 links x theta, 3 actuators x (friction, cylinder, valve_coefficients)
    controller.reset()
    rng = np.random.default_rng(11)
    moved = set()
    for _ in range(400):
        sensors, references = nominal(controller)
        for joint in JOINTS:
            sensors[f"q.{joint}"] += rng.normal(0, 0.2)
            sensors[f"dq.{joint}"] = rng.normal(0, 0.5)
            references[f"ddq_d.{joint}"] = rng.normal(0, 2)
        for a in ACTUATORS:
            sensors[f"p_a.{a}"], sensors[f"p_b.{a}"] = rng.uniform(0.5e6, 19.5e6, 2)
        out = controller.step(sensors, references)
        for subsystem, group in groups:
            lower = controller.get_param(f"{subsystem}.{group}_lower")
            upper = controller.get_param(f"{subsystem}.{group}_upper")
            nominal_value = controller.get_param(f"{subsystem}.{group}")
            values = np.array([out[f"theta_hat.{subsystem}.{name}"] for name in ELEMENTS[group]])
            assert values.size == lower.size
            assert np.all(values >= lower) and np.all(values <= upper), (subsystem, group)
            if np.any(values != nominal_value):
                moved.add((subsystem, group))
    assert len(moved) == len(groups)  # the adaptation actually ran for every group


def test_wrapper_names_unknown_and_missing_signals(arm_controller):
    """The Python wrapper's fast path still refuses a wrong signal set, naming the signal."""
    import pytest

    sensors = {n: 7e6 for n in arm_controller.sensor_names}
    references = {n: 0.0 for n in arm_controller.reference_names}
    with pytest.raises(KeyError, match="unknown sensor signal\\(s\\): bogus"):
        arm_controller.step({**sensors, "bogus": 1.0}, references)
    with pytest.raises(KeyError, match="missing sensor signal\\(s\\): p_s"):
        arm_controller.step({k: v for k, v in sensors.items() if k != "p_s"}, references)
    with pytest.raises(KeyError, match="missing reference signal\\(s\\): q_d.lift"):
        arm_controller.step(sensors, {k: v for k, v in references.items() if k != "q_d.lift"})
    out = arm_controller.step(sensors, references)
    assert set(out) == {*arm_controller.output_names, "status"}
    assert all(isinstance(v, float) for k, v in out.items() if k != "status")
