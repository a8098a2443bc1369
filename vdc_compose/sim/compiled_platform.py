"""The arm on a moving platform, compiled: ``PlatformArmPlant`` with its step in C.

The prescribed platform motion (sim/platform.py) is written symbolically in the time:
the same sinusoids, the same central differences for the base twist and its rate (so the
C and the Python plant integrate the same equations). The base enters the rigid body as
the first body's angular velocity, angular acceleration and classical linear
acceleration with gravity rotated into the base frame (``TreeDynamics.rnea``), which is
``M_aa qddot_a = tau_a - h_a - M_ab a_base`` of the Python plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca

from vdc_compose.sim.compiled_plant import FUNCTIONS, CompiledArmPlant, Tape, _Call, _Fields
from vdc_compose.sim.platform import PlatformArmPlant, PlatformMotion


def symbolic_pose(motion: PlatformMotion, t):
    """``PlatformMotion.pose`` in CasADi: [x, y, z, roll, pitch, yaw]."""
    (ar, fr), (ap, fp), (az, fz) = motion.roll, motion.pitch, motion.heave
    return [0.0, 0.0, az * ca.sin(2 * ca.pi * fz * t), ar * ca.sin(2 * ca.pi * fr * t),
            ap * ca.sin(2 * ca.pi * fp * t), 0.0]  # fmt: skip


def symbolic_rotation(rpy) -> ca.SX:
    """``sim.platform._rotation``: roll-pitch-yaw to a rotation matrix."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = ca.cos(r), ca.sin(r), ca.cos(p), ca.sin(p), ca.cos(y), ca.sin(y)
    return ca.vertcat(
        ca.horzcat(cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        ca.horzcat(sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        ca.horzcat(-sp, cp * sr, cp * cr),
    )


def _twist(motion: PlatformMotion, t) -> ca.SX:
    """``PlatformArmPlant._base_twist``'s inner ``twist``: base-frame [v; w] by central differences."""
    h = 1e-6
    pose_p, pose_m, pose = symbolic_pose(motion, t + h), symbolic_pose(motion, t - h), symbolic_pose(motion, t)
    rotation = symbolic_rotation(pose[3:])
    linear = rotation.T @ ca.vertcat(*[(pose_p[i] - pose_m[i]) / (2 * h) for i in range(3)])
    rate = (symbolic_rotation(pose_p[3:]) - symbolic_rotation(pose_m[3:])) / (2 * h)
    w = rotation.T @ rate  # skew(omega_body)
    return ca.vertcat(linear, w[2, 1], w[0, 2], w[1, 0])


@dataclass
class CompiledPlatformArmPlant(CompiledArmPlant, PlatformArmPlant):
    """``PlatformArmPlant`` (same state, ``base_twist``, ``tcp_inertial``) stepped in C; the
    motion's amplitudes and frequencies and the gravity are run-time parameters."""

    def __post_init__(self):
        super().__post_init__()
        n_p = max(self.parameters.size, 1)
        self._twist_call = _Call(self._library, "platform_base_twist", self._sizes["platform_base_twist"], [1, n_p],
                                 [12])  # fmt: skip
        self._set_parameters()

    def library_functions(self) -> tuple[str, ...]:
        return (*FUNCTIONS, "platform_base_twist")

    def _extra_calls(self) -> list:
        call = self.__dict__.get("_twist_call")
        return [call] if call is not None else []

    def read_parameters(self, tape: Tape) -> dict:
        out = super().read_parameters(tape)
        motion = _Fields(self.motion, tape, ("motion",))
        out["motion"] = SimpleNamespace(roll=motion.roll, pitch=motion.pitch, heave=motion.heave)  # read now
        out["gravity"] = [tape(("platform_gravity", k), float(g)) for k, g in enumerate(self.full.gravity.linear)]
        return out

    def base_twist(self, t: float):
        """``PlatformArmPlant.base_twist`` from the C: twist [v; w] and its rate at ``t``."""
        out = self._twist_call((t,))
        return out[:6].copy(), out[6:].copy()

    def extra_functions(self, p) -> list[ca.Function]:
        t = ca.SX.sym("time")
        twist, twist_rate = self.symbolic_twist(t)
        return [ca.Function("platform_base_twist", [t, p], [ca.vertcat(twist, twist_rate)], {"cse": True})]

    def symbolic_twist(self, time):
        """``PlatformArmPlant._base_twist``: the twist and its rate by central differences."""
        h = 1e-4
        motion = self._sym["motion"]
        twist_rate = (_twist(motion, time + h) - _twist(motion, time - h)) / (2 * h)
        return _twist(motion, time), twist_rate

    def symbolic_base(self, time):
        twist, twist_rate = self.symbolic_twist(time)
        v, w = twist[:3], twist[3:]
        rotation = symbolic_rotation(symbolic_pose(self._sym["motion"], time)[3:])
        gravity = ca.vertcat(*[ca.SX(g) for g in self._sym["gravity"]])
        # classical linear acceleration of the base origin (spatial + w x v), gravity as an
        # upward acceleration in base coordinates
        return w, twist_rate[3:], twist_rate[:3] + ca.cross(w, v) - rotation.T @ gravity
