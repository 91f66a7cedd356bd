"""Track odometry at 50 Hz: the drive sprockets' measured track speeds, with noise.

It measures the *track* (belt) speed, not the ground speed: on slip the two differ, as on the
real vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_bridge.sim_config import OdometryConfig


@dataclass(frozen=True)
class TrackOdometry:
    stamp_ns: int
    left_mps: float
    right_mps: float


class TrackOdometer:
    def __init__(self, config: OdometryConfig, rng: np.random.Generator):
        self.config = config
        self._rng = rng

    def measure(self, left_true_mps: float, right_true_mps: float, stamp_ns: int) -> TrackOdometry:
        n = self._rng.normal(0.0, self.config.speed_noise_std_mps, 2)
        return TrackOdometry(stamp_ns, float(left_true_mps + n[0]), float(right_true_mps + n[1]))
