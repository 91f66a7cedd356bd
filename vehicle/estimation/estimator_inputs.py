"""What arrived since the last control cycle, handed to ``StateEstimator.step``."""

from __future__ import annotations

from dataclasses import dataclass, field

from vehicle.estimation.attitude_sample import AttitudeSample
from vehicle.estimation.gnss_fix import GnssFix
from vehicle.estimation.imu_sample import ImuSample
from vehicle.estimation.track_speeds import TrackSpeeds


@dataclass(frozen=True)
class EstimatorInputs:
    """``None`` means nothing of that kind arrived this cycle (normal: odometry comes every second
    cycle, GNSS every tenth); it is not an error. ``imu`` may hold zero, one or several samples."""

    imu: list[ImuSample] = field(default_factory=list)
    attitude: AttitudeSample | None = None
    odometry: TrackSpeeds | None = None
    gnss: GnssFix | None = None
