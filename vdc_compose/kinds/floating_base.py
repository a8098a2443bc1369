"""Floating base: the SOG root on a moving platform (thesis section 3.2.1, P-III).

Its velocity and acceleration (base frame) and pose (inertial frame) are sensor
estimates; ``V_r = V`` at the base cut (thesis eq. 3.3), so the VPF it drives is zero
exactly as for a fixed base. Gravity is rotated into the base frame with the pose.
"""

from __future__ import annotations

import math
from typing import Literal

import casadi as ca
from pydantic import Field, field_validator

from vdc_compose.kinds.fixed_base import KINEMATIC_BUFFERS
from vdc_compose.kinds.model import (
    Kernel,
    ModelBuilder,
    Param,
    Signal,
    SubsystemModel,
    kernel_function,
    ref_buffer,
    ref_param,
    ref_signal,
)
from vdc_compose.kinds.protocol import Kind
from vdc_compose.symbolic.spatial import rot_rpy
from vdc_compose.variant.schema import Model, Name, Vec3

BASE_SIGNAL_GROUPS = ("velocity", "acceleration", "pose")


class FloatingBase(Model):
    """A 6-DOF moving platform whose motion comes in as sensor estimates (IMU), thesis
    section 3.2.1 / P-III: ``v_base.*``, ``dv_base.*`` in the base frame and ``pose_base.*``
    (position and roll-pitch-yaw in the inertial frame). The base cut has ``V_r = V``."""

    kind: Literal["floating"]
    name: Name = "base"
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="gravitational acceleration, inertial frame [m/s^2]")
    signals: tuple[Literal["velocity", "acceleration", "pose"], ...] = Field(
        description="estimate groups the platform provides: velocity, acceleration and pose (all needed)"
    )

    @field_validator("signals")
    @classmethod
    def _all_groups(cls, signals):
        missing = [g for g in BASE_SIGNAL_GROUPS if g not in signals]
        if missing:
            raise ValueError(f"a floating base needs its {', '.join(missing)} estimate signals "
                             f"(v_base.*, dv_base.*, pose_base.*); add them to 'signals'")  # fmt: skip
        return signals


VELOCITY = ("vx", "vy", "vz", "wx", "wy", "wz")
POSE = ("x", "y", "z", "roll", "pitch", "yaw")


# Plausible motion of a crane's carrier (a truck, a vessel, a forwarder), per axis: beyond
# it a sensor value is outside its physical range (status bit sensor_range).
PLAUSIBLE_VELOCITY = (50.0, 50.0, 50.0, 10.0, 10.0, 10.0)  # m/s, rad/s
PLAUSIBLE_ACCELERATION = (100.0, 100.0, 100.0, 100.0, 100.0, 100.0)  # m/s^2 (~10 g), rad/s^2
PLAUSIBLE_POSE = (1.0e5, 1.0e5, 1.0e5, math.pi / 2, math.pi / 2, 1.0e3)  # m; roll, pitch; unwrapped yaw


def build(base: FloatingBase, prefix: str) -> SubsystemModel:
    name = base.name
    model = ModelBuilder(name, "floating_base")
    model.params.append(Param("gravity", tuple(base.gravity), "m/s^2", "gravitational acceleration, inertial frame"))
    units_v = ("m/s",) * 3 + ("rad/s",) * 3
    units_a = ("m/s^2",) * 3 + ("rad/s^2",) * 3
    units_p = ("m",) * 3 + ("rad",) * 3
    for axis, unit, limit in zip(VELOCITY, units_v, PLAUSIBLE_VELOCITY):
        model.sensors.append(Signal(f"v_base.{axis}", unit, f"platform velocity {axis}, base frame (estimate)",
                                    (-limit, limit)))  # fmt: skip
    for axis, unit, limit in zip(VELOCITY, units_a, PLAUSIBLE_ACCELERATION):
        model.sensors.append(Signal(f"dv_base.{axis}", unit, f"d/dt of v_base.{axis} (estimate)", (-limit, limit)))
    for axis, unit, limit in zip(POSE, units_p, PLAUSIBLE_POSE):
        model.sensors.append(Signal(f"pose_base.{axis}", unit, f"platform pose {axis}, inertial frame",
                                    (-limit, limit)))  # fmt: skip
    model.gathers = [
        (ref_buffer(name, "velocity", 6), [ref_signal("sensor", f"v_base.{a}") for a in VELOCITY]),
        (ref_buffer(name, "acceleration", 6), [ref_signal("sensor", f"dv_base.{a}") for a in VELOCITY]),
        (ref_buffer(name, "pose", 6), [ref_signal("sensor", f"pose_base.{a}") for a in POSE]),
    ]
    velocity, acceleration = ca.SX.sym("velocity", 6), ca.SX.sym("acceleration", 6)
    pose, gravity = ca.SX.sym("pose", 6), ca.SX.sym("gravity", 3)
    orientation = rot_rpy(pose[3:6])  # ^I R_B
    g_up = orientation.T @ (-gravity)
    function = kernel_function(
        f"{prefix}_{name}_forward", [velocity, acceleration, pose, gravity],
        [velocity, velocity, acceleration, g_up], ["velocity", "acceleration", "pose", "gravity"],
        [n for n, _ in KINEMATIC_BUFFERS],
    )  # fmt: skip
    model.kernels.append(Kernel(
        "forward", function,
        (ref_buffer(name, "velocity", 6), ref_buffer(name, "acceleration", 6), ref_buffer(name, "pose", 6),
         ref_param(name, "gravity", 3)),
        tuple(ref_buffer(name, n, size) for n, size in KINEMATIC_BUFFERS)))  # fmt: skip
    return model.freeze()


def ledger(ctx, node):
    """Boundary: V_r = V at the base (thesis eq. 3.3), so e = 0 and p = 0 at its cuts."""
    from vdc_compose.kinds.fixed_base import root_ledger

    return root_ledger(ctx, node, "floating_base", "floating base V_r = V")


KIND = Kind("floating_base", "base", "floating base: a 6-DOF moving platform measured by an IMU (thesis 3.2.1)",
            lambda base, ctx: build(base, ctx.prefix), ledger, schema=FloatingBase, tag="floating",
            moving_base=True,
            pictures={"floating_base": ("#d9ead3", "box", False, "floating base (IMU estimates)")})  # fmt: skip
