"""The arm on a moving platform: prescribed 6-DOF base motion (P-III simulation).

The arm's rigid-body dynamics is Pinocchio's on the URDF with a free-flyer root; the
platform motion (roll, pitch, heave sinusoids) is prescribed, so the arm joints obey
``M_aa qddot_a = tau_a - h_a - M_ab a_base``. The IMU estimates the controller gets are
the exact platform twist (base frame), its derivative, and the pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vdc_compose.sim.plant import ArmPlant
from vdc_compose.urdf import to_urdf


@dataclass(frozen=True)
class PlatformMotion:
    """Sinusoidal roll, pitch and heave (amplitudes in rad and m, frequencies in Hz)."""

    roll: tuple[float, float] = (math.radians(3.0), 0.3)
    pitch: tuple[float, float] = (math.radians(2.0), 0.2)
    heave: tuple[float, float] = (0.05, 0.5)

    def pose(self, t: float) -> np.ndarray:
        (ar, fr), (ap, fp), (az, fz) = self.roll, self.pitch, self.heave
        return np.array([0.0, 0.0, az * math.sin(2 * math.pi * fz * t),
                         ar * math.sin(2 * math.pi * fr * t), ap * math.sin(2 * math.pi * fp * t), 0.0])  # fmt: skip

    def poses(self, times: np.ndarray) -> np.ndarray:
        """``pose`` at every time of ``times`` (rows), the same numbers as one call per time."""
        (ar, fr), (ap, fp), (az, fz) = self.roll, self.pitch, self.heave
        return np.array([[0.0, 0.0, az * math.sin(2 * math.pi * fz * t), ar * math.sin(2 * math.pi * fr * t),
                          ap * math.sin(2 * math.pi * fp * t), 0.0] for t in times.tolist()])  # fmt: skip


def _rotation(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])  # fmt: skip


@dataclass
class PlatformArmPlant(ArmPlant):
    motion: PlatformMotion = field(default_factory=PlatformMotion)

    def __post_init__(self):
        import pinocchio as pin

        super().__post_init__()
        self.full = pin.buildModelFromXML(to_urdf(self.variant), pin.JointModelFreeFlyer())
        for inertia in self.full.inertias:
            inertia.mass = inertia.mass * self.options.mass_scale
            inertia.inertia = inertia.inertia * self.options.mass_scale
        self.full.gravity.linear = np.array(self.variant.base.gravity, dtype=float)
        self.full_data = self.full.createData()
        self._v_index = [self.full.joints[self.full.getJointId(n)].idx_v for n in self.joint_names]
        self._q_index = [self.full.joints[self.full.getJointId(n)].idx_q for n in self.joint_names]
        if self.payload_mount is not None:  # the free flyer comes first: one joint id more
            self._full_payload_joint = int(self.full.frames[self.full.getFrameId(self.payload_mount.frame)].parentJoint)

    def _payload_models(self) -> list[tuple[object, int]]:
        return [*super()._payload_models(), (self.full, self._full_payload_joint)]

    def base_twist(self, t: float):
        """Base-frame twist [v; w] and its derivative, by central differences of the pose
        (cached: the RK4 stages revisit the same instants)."""
        cache = self.__dict__.setdefault("_twist_cache", {})
        if t not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[t] = self._base_twist(t)
        return cache[t]

    def _base_twist(self, t: float):
        def twist(t):
            h = 1e-6
            pose_p, pose_m = self.motion.pose(t + h), self.motion.pose(t - h)
            rotation = _rotation(self.motion.pose(t)[3:])
            linear = rotation.T @ ((pose_p[:3] - pose_m[:3]) / (2 * h))
            rate = (_rotation(pose_p[3:]) - _rotation(pose_m[3:])) / (2 * h)
            w = rotation.T @ rate  # skew(omega_body)
            return np.array([*linear, w[2, 1], w[0, 2], w[1, 0]])

        h = 1e-4
        return twist(t), (twist(t + h) - twist(t - h)) / (2 * h)

    def _configuration(self, q, t):
        import pinocchio as pin

        pose = self.motion.pose(t)
        quaternion = pin.Quaternion(_rotation(pose[3:]))
        qq = np.zeros(self.full.nq)
        qq[:3], qq[3:7] = pose[:3], quaternion.coeffs()
        qq[self._q_index] = q
        return qq

    def joint_acceleration(self, q, dq, tau) -> np.ndarray:
        pin = self._pin
        t = self.time
        qq = self._configuration(q, t)
        twist, twist_rate = self.base_twist(t)
        vv = np.zeros(self.full.nv)
        vv[:6], vv[self._v_index] = twist, dq
        mass = pin.crba(self.full, self.full_data, qq)
        mass = np.triu(mass) + np.triu(mass, 1).T
        bias = pin.nonLinearEffects(self.full, self.full_data, qq, vv)
        a, b = self._v_index, list(range(6))
        rhs = tau - bias[a] - mass[np.ix_(a, b)] @ twist_rate
        return np.linalg.solve(mass[np.ix_(a, a)], rhs)

    def tcp_inertial(self, q, t, link: str, offset) -> np.ndarray:
        return self.tcp_inertial_path(np.asarray(q, dtype=float)[None, :], np.array([t]), link, offset)[0]

    def tcp_inertial_path(self, qs: np.ndarray, times: np.ndarray, link: str, offset) -> np.ndarray:
        """The point ``offset`` of the frame of ``link`` (a link or the tool) in the inertial
        frame, at every row of ``qs`` and time of ``times``."""
        pin = self._pin
        frame = self.full.getFrameId(link)
        if frame >= self.full.nframes:
            raise ValueError(f"'{link}' is no link or tool of {self.variant.name}")
        placements = self.full_data.oMf
        offset = np.asarray(offset, dtype=float)
        out = np.empty((len(qs), 3))
        for k, (q, t) in enumerate(zip(qs, times.tolist())):
            pin.forwardKinematics(self.full, self.full_data, self._configuration(q, t))
            pin.updateFramePlacement(self.full, self.full_data, frame)
            out[k] = placements[frame].act(offset)
        return out
