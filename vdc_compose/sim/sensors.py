"""What the controller sees: quantised encoders, noisy pressures, the expected filters.

Encoders have 16384 increments per revolution (PAPER_RESULTS.md); joint velocity is
the backward difference of the quantised position. Velocities and pressures are low-pass
filtered with a second-order filter at 24 Hz (critically damped, two first-order stages,
as in the XS 031 simulation of HYDRAULIC_CRANE_PARAMETERS.md); pressure noise is white
with the given standard deviation. Noise is seeded: the same scenario twice gives the
same traces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ENCODER_COUNTS = 16384


@dataclass(frozen=True)
class SensorOptions:
    encoder_counts: int = ENCODER_COUNTS
    prismatic_resolution: float = 1e-5  # m per count for prismatic joints
    filter_hz: float = 24.0
    pressure_noise_std: float = 700.0  # Pa (noise power 5e5 Pa^2)
    ideal: bool = False  # pass the true state through (for tests of the loop itself)


class SecondOrderLowPass:
    """Two cascaded first-order stages (exact discretisation), state per channel."""

    def __init__(self, size: int, cutoff_hz: float, period: float, initial=None):
        self.alpha = math.exp(-2 * math.pi * cutoff_hz * period)
        start = np.zeros(size) if initial is None else np.array(initial, dtype=float)
        self.stage1, self.stage2 = start.copy(), start.copy()

    def __call__(self, value: np.ndarray) -> np.ndarray:
        a = self.alpha
        self.stage1 = a * self.stage1 + (1 - a) * value
        self.stage2 = a * self.stage2 + (1 - a) * self.stage1
        return self.stage2


class SensorModel:
    def __init__(self, joint_types: list[str], n_actuators: int, period: float, options: SensorOptions,
                 seed: int, q0, pressures0):  # fmt: skip
        self.options = options
        self.period = period
        self.rng = np.random.default_rng(seed)
        self.resolution = np.array([2 * math.pi / options.encoder_counts if t == "revolute"
                                    else options.prismatic_resolution for t in joint_types])  # fmt: skip
        self.previous = self.quantise(np.asarray(q0, dtype=float))
        self.velocity_filter = SecondOrderLowPass(len(joint_types), options.filter_hz, period)
        self.pressure_filter = SecondOrderLowPass(2 * n_actuators, options.filter_hz, period, pressures0)

    def quantise(self, q: np.ndarray) -> np.ndarray:
        return np.round(q / self.resolution) * self.resolution

    def measure(self, q: np.ndarray, dq: np.ndarray, pressures: np.ndarray):
        if self.options.ideal:
            return q.copy(), dq.copy(), pressures.copy()
        q_measured = self.quantise(q)
        velocity = self.velocity_filter((q_measured - self.previous) / self.period)
        self.previous = q_measured
        noisy = pressures + self.rng.normal(0.0, self.options.pressure_noise_std, pressures.size)
        return q_measured, velocity, self.pressure_filter(noisy)
