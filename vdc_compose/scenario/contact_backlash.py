"""Scenario fields of the gear-backlash and HSEA contact experiments (P-II, P-V, P-VI): the
gear gap and the contact wall of the plant, the linear P-V controller as a named baseline,
and the metrics over time windows (steady-state error, forces, free-space error, learned
parameters). Joined into the scenario schema by ``scenario/schema.py``.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, StrictBool, StrictFloat, StrictInt


def finite(value):
    """NaN and infinity are refused before any bound is checked (NaN would read as out of
    bounds, an infinite duration or position would run into a traceback)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError("must be a finite number")
    return value


Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=40)]
# every number of a scenario file is finite
Real = Annotated[StrictFloat | StrictInt, BeforeValidator(finite)]
Positive = Annotated[Real, Field(gt=0)]
NonNegative = Annotated[Real, Field(ge=0)]
Window = tuple[NonNegative, NonNegative]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class BearingFriction(_Model):
    """Friction of the joint bearing a rack-and-pinion drives (the slew bearing), on the load
    side of the gap: ``(T_c + (T_s - T_c) exp(-(v / v_s)^2)) tanh(v / v_e) + b v`` with
    ``T_s = stribeck_ratio T_c`` (sim/gear_backlash.py). The controller does not model it."""

    coulomb: NonNegative = Field(0.0, description="Coulomb torque T_c [N m]")
    stribeck_ratio: Annotated[Real, Field(ge=1)] = Field(1.3, description="breakaway over Coulomb torque T_s / T_c")
    stribeck_velocity: Positive = Field(0.01, description="Stribeck velocity v_s [rad/s]")
    viscous: NonNegative = Field(0.0, description="viscous coefficient b [N m s/rad]")
    smoothing: Positive = Field(2.0e-5, description="zero-speed band v_e of the tanh sign [rad/s]")


class JointGap(_Model):
    """The gear gap of one joint; a value not given is the backlash's own (gap, stiffness, damping)."""

    gap: NonNegative | None = Field(None, description="whole gap at the joint [rad]")
    stiffness: Positive | None = Field(None, description="tooth mesh stiffness at the joint [N m/rad]")
    damping: NonNegative | None = Field(None, description="tooth mesh damping at the joint [N m s/rad]")
    drive_inertia: Positive | None = Field(
        None,
        description="inertia of the gear's driving side (rack, piston, motor) at the joint [kg m^2]; "
        "default rack_mass u_p^2 of a rack and pinion (other geared kinds need it)",
    )


class GearBacklash(_Model):
    """The true gear gap (plant model gear_backlash): the gear's driving side is a body of its own,
    meshing through a dead zone of this width as a stiff spring-damper. Without ``joints`` every
    rack-and-pinion gear has it; with ``joints`` only the named joints' gears do."""

    gap: NonNegative = Field(0.0027, description="whole gap at the joint [rad] (P-II Fig. 5: c_r - c_l = 2.7 mrad)")
    stiffness: Positive = Field(1.5e6, description="tooth mesh stiffness at the joint [N m/rad]")
    damping: NonNegative = Field(170.0, description="tooth mesh damping at the joint [N m s/rad]")
    bearing_friction: BearingFriction = Field(
        BearingFriction(), description="friction of the geared joint's bearing (default none)"
    )
    joints: dict[Name, JointGap] = Field(
        default_factory=dict,
        description="joint name -> its gap: a gap on these joints' gears only (any geared actuator kind: rack "
        "and pinion, helical rotary, hydraulic motor); empty: every rack and pinion",
    )

    def per_joint(self) -> tuple[tuple[str, float, float, float, float], ...]:
        """``(joint, gap, stiffness, damping, drive inertia or 0)`` of every named joint."""
        return tuple((joint, self.gap if g.gap is None else g.gap, g.stiffness or self.stiffness,
                      self.damping if g.damping is None else g.damping, g.drive_inertia or 0.0)
                     for joint, g in self.joints.items())  # fmt: skip


class ContactWall(_Model):
    """A unilateral spring-damper obstacle in the path of the HSEA load (plant model hsea): it
    pushes back once the load passes ``position`` and never pulls."""

    position: Real = Field(description="where the load touches the wall, in its joint coordinate [m]")
    stiffness: Positive = Field(description="wall stiffness [N/m] (steel stop 2e7, rubber pad 2e5)")
    damping: NonNegative = Field(0.0, description="wall damping [N s/m]")


class LinearBaseline(_Model):
    """The variant composed with ``controller: linear`` (the P-V linear state feedback with
    position-based impedance control of the HSEA rig, no certificate), cached by input hash."""

    kind: Literal["linear"] = "linear"
    name: Name
    params: dict[str, Real | list[Real]] = Field(
        default_factory=dict, description="run-time parameters of the linear controller by manifest name"
    )


class OnJoints(_Model):
    """A per-joint library metric on the listed joints only (the slew of the backlash runs)."""

    metric: Literal["rmse_deg", "max_error_deg"] = Field(description="the library metric")
    joints: tuple[Name, ...] = Field(min_length=1, description="the joints it is reported for")


class SteadyStateError(_Model):
    """Tracking error of one joint while the reference holds: the mean error in every window,
    then the mean (or the largest) over the windows [deg, or mm for a prismatic joint]."""

    steady_state_error: Name = Field(description="the joint")
    windows: Literal["holds"] | tuple[Window, ...] = Field(
        "holds",
        description="holds: the last window_s of every hold after a move of the reference; "
        "or a list of [t0, t1] (t0 <= t < t1) [s]",
    )
    window_s: Positive = Field(1.0, description="length of the window at the end of each hold [s]")
    signed: StrictBool = Field(False, description="mean of the signed error q_d - q instead of its magnitude")
    over_windows: Literal["mean", "max"] = Field("mean", description="how the windows' values are combined")
    last: Annotated[StrictInt, Field(ge=1)] | None = Field(None, description="only the last N windows")
    label: Name | None = Field(None, description="result name <label>.<run>; default steady_state_error_deg (or _mm)")


class ForceMetric(_Model):
    """A force of the HSEA runs: the true force on the wall, the controller's spring estimate
    of it (output f_e.<joint>), or the estimate's error |f_e - wall force| [N]."""

    force: Literal["obstacle", "spring_estimate", "estimate_error"] = Field(description="which force")
    statistic: Literal["peak", "mean"] = Field("peak", description="largest value, or the mean")
    window: Window | None = Field(None, description="[t0, t1] (t0 <= t < t1) [s]; default: the whole run")
    label: Name | None = Field(None, description="result name <label>.<run>; default <statistic>_<force>_force_n")


class FreeSpaceError(_Model):
    """Largest tracking error of the joint pushing into the wall while it is free of it: before
    the first contact (<label>.<run>.positive) and on the return once the load and the reference
    are off the wall, until settle_s after the last move (<label>.<run>.negative) [mm or deg]."""

    free_space_error: Name = Field(description="the joint that meets the wall")
    settle_s: NonNegative = Field(0.5, description="how long after the end of the last move the return counts [s]")
    label: Name = Field("free_space_error_mm", description="result name")


class Learned(_Model):
    """The adapted parameters a run ends with: every controller output ``<learned>.<name>`` as
    ``<label>_final.<name>`` (theta_hat.backlash_slew.right_offset -> theta_bc_final.right_offset)."""

    learned: str = Field(description="output name prefix, e.g. theta_hat.backlash_slew")
    run: Name = Field(description="the run (a composed controller)")
    label: Name = Field(description="result name prefix; also the stem of its plot")


# the discriminating key of each mapping, for the metric union of scenario/schema.py
WINDOW_METRIC_KEYS = {"steady_state_error": "metric-steady-state", "force": "metric-force",
                      "free_space_error": "metric-free-space", "learned": "metric-learned",
                      "metric": "metric-on-joints"}  # fmt: skip
PLANT_VALUES = {
    "backlash_true": "the plant's true gear gap [rad] (plant model gear_backlash; backlash_true.<joint> "
    "per joint of backlash.joints)"
}


def default_label(metric: SteadyStateError | ForceMetric, prismatic: bool = False) -> str:
    """The result name of a steady-state or force metric without a label."""
    if isinstance(metric, ForceMetric):
        return metric.label or f"{metric.statistic}_{metric.force}_force_n"
    return metric.label or ("steady_state_error_mm" if prismatic else "steady_state_error_deg")
