"""IMU at 100 Hz: gyro and accelerometer in the body frame, with white noise and random-walk bias.

The accelerometer measures specific force f = Rᵀ (a − g), g = (0, 0, −9.81) m/s²: at rest it reads
+9.81 m/s² on z. ``a`` is the mean acceleration over the IMU period (velocity difference), which is
what an IMU's internal averaging filter reports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_bridge.sim_config import ImuConfig

GRAVITY_WORLD = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class ImuMeasurement:
    stamp_ns: int
    angular_velocity_radps: np.ndarray  # (3,) body frame
    linear_acceleration_mps2: np.ndarray  # (3,) specific force, body frame


class Imu:
    def __init__(self, config: ImuConfig, rng: np.random.Generator, period_s: float):
        self.config = config
        self._rng = rng
        self._period_s = period_s
        self.gyro_bias = rng.normal(0.0, config.gyro_bias_std_radps, 3)
        self.accel_bias = rng.normal(0.0, config.accel_bias_std_mps2, 3)
        self._last_velocity: np.ndarray | None = None

    def measure(self, rotation_world: np.ndarray, velocity_world: np.ndarray,
                angular_velocity_world: np.ndarray, stamp_ns: int) -> ImuMeasurement:
        cfg, dt = self.config, self._period_s
        accel_world = np.zeros(3) if self._last_velocity is None else (velocity_world - self._last_velocity) / dt
        self._last_velocity = np.array(velocity_world, dtype=float)
        self.gyro_bias = self.gyro_bias + self._rng.normal(0.0, cfg.gyro_bias_walk_radps_per_sqrt_s * np.sqrt(dt), 3)
        self.accel_bias = self.accel_bias + self._rng.normal(0.0, cfg.accel_bias_walk_mps2_per_sqrt_s * np.sqrt(dt), 3)
        gyro = rotation_world.T @ angular_velocity_world + self.gyro_bias + self._rng.normal(0, cfg.gyro_noise_std_radps, 3)
        specific_force = rotation_world.T @ (accel_world - GRAVITY_WORLD)
        accel = specific_force + self.accel_bias + self._rng.normal(0, cfg.accel_noise_std_mps2, 3)
        return ImuMeasurement(stamp_ns, gyro, accel)
