"""Roll and pitch from the IMU alone, for a vehicle without an INS attitude message.

The safety gate stops on roll or pitch beyond the vehicle's limits and the planner reads them; a vehicle whose
protocol carries IMU rates and accelerations but no ATTITUDE gets them from an attitude and heading reference
system on those samples: x-io Technologies' Fusion AHRS (``imufusion``, a C library; a complementary filter
of the gyro with the accelerometer's gravity direction, without a magnetometer: yaw drifts and is not used —
the estimator takes heading from GNSS). Fusion rejects the accelerometer while the vehicle's own
acceleration tilts it more than ``acceleration_rejection_deg`` and recovers after ``rejection_timeout_s``; it
starts with a high gain for its first seconds (``settled`` False until then: the gate does not engage on an
attitude still settling). Axes: the IMU's body frame, x forward, y left, z up (the NWU convention).
"""

from __future__ import annotations

import math

import imufusion
import numpy as np

from vehicle.estimation.estimator_inputs import ImuSample
from vehicle.estimation.imu_attitude_config import ImuAttitudeConfig

STANDARD_GRAVITY = 9.80665


class ImuAttitude:
    """Feeds 100 Hz IMU samples to Fusion; ``roll_rad`` / ``pitch_rad`` of the latest, NaN before the first."""

    def __init__(self, config: ImuAttitudeConfig = ImuAttitudeConfig(), sample_rate_hz: float = 100.0) -> None:
        settings = imufusion.AhrsSettings()
        settings.convention = imufusion.CONVENTION_NWU
        settings.gain = config.gain
        settings.gyroscope_range = config.gyroscope_range_dps
        settings.acceleration_rejection = config.acceleration_rejection_deg
        settings.rejection_timeout = int(round(config.rejection_timeout_s * sample_rate_hz))
        settings.sample_rate = int(round(sample_rate_hz))
        self._ahrs = imufusion.Ahrs()
        self._ahrs.set_settings(settings)
        self.samples = 0
        self.rejected = 0  # samples with a non-finite value, never fed
        self.roll_rad = float("nan")
        self.pitch_rad = float("nan")

    @property
    def settled(self) -> bool:
        """Fed at least once and past Fusion's start-up (its high-gain alignment)."""
        return self.samples > 0 and not self._ahrs.get_flags().startup

    def add(self, sample: ImuSample) -> None:
        gyro, accel = np.asarray(sample.gyro_radps, float), np.asarray(sample.accel_mps2, float)
        if gyro.shape != (3,) or accel.shape != (3,) or not (np.isfinite(gyro).all() and np.isfinite(accel).all()):
            self.rejected += 1
            return
        self._ahrs.update_no_magnetometer(np.degrees(gyro), accel / STANDARD_GRAVITY)
        roll_deg, pitch_deg, _ = imufusion.quaternion_to_euler(self._ahrs.get_quaternion())
        self.roll_rad, self.pitch_rad = math.radians(roll_deg), math.radians(pitch_deg)
        self.samples += 1
