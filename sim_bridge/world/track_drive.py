"""Actuator model of the two track drives: acceleration limit, then first-order lag.

What a hydraulic or electric track drive does to a speed setpoint: it cannot change speed faster
than ``max_accel_mps2`` and it follows with time constant ``lag_s``. Pure and deterministic, so it is
tested without the physics engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class TrackDrive:
    max_speed_mps: float
    max_accel_mps2: float
    lag_s: float
    left_mps: float = 0.0
    right_mps: float = 0.0
    _ramp_left: float = 0.0
    _ramp_right: float = 0.0

    def step(self, left_cmd_mps: float, right_cmd_mps: float, dt_s: float) -> tuple[float, float]:
        """Advance by ``dt_s`` towards the commanded speeds; returns the actual track speeds.

        A non-finite command is treated as zero (the drive's own fail-safe), never propagated.
        """
        left_cmd = _clean(left_cmd_mps, self.max_speed_mps)
        right_cmd = _clean(right_cmd_mps, self.max_speed_mps)
        dv = self.max_accel_mps2 * dt_s
        self._ramp_left += min(max(left_cmd - self._ramp_left, -dv), dv)
        self._ramp_right += min(max(right_cmd - self._ramp_right, -dv), dv)
        alpha = 1.0 - math.exp(-dt_s / self.lag_s) if self.lag_s > 0 else 1.0
        self.left_mps += alpha * (self._ramp_left - self.left_mps)
        self.right_mps += alpha * (self._ramp_right - self.right_mps)
        return self.left_mps, self.right_mps


def _clean(value: float, limit: float) -> float:
    if not math.isfinite(value):
        return 0.0
    return min(max(value, -limit), limit)
