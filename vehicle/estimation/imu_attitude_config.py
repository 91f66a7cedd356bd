"""``[imu_attitude]``: the AHRS settings for a vehicle without an INS attitude (vehicle/estimation/imu_attitude.py)."""

from __future__ import annotations

from pydantic import Field

from foundation.config import StrictModel


class ImuAttitudeConfig(StrictModel):
    """``[imu_attitude]``: the AHRS used where the vehicle sends no ATTITUDE message."""

    gain: float = Field(0.25, gt=0.0, le=10.0, description="Fusion's gain: the accelerometer's weight against the gyro")
    acceleration_rejection_deg: float = Field(
        5.0, ge=0.0, le=90.0, description="the accelerometer is ignored while it disagrees with the gyro by more")
    rejection_timeout_s: float = Field(5.0, gt=0.0, le=60.0,
                                       description="after this long rejecting, the AHRS re-aligns to the accelerometer")
    gyroscope_range_dps: float = Field(2000.0, gt=0.0, le=10_000.0, description="the gyro's range (over-range recovery)")
