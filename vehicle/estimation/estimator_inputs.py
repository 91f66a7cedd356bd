"""The estimator's inputs as the decoders hand them over: IMU samples (docs/design.md §4: body frame x
forward, y left, z up), the INS attitude, the track speeds, the GNSS fix (CAN or NMEA), a GNSS true heading
(NMEA HDT / THS, already in the world frame) — and ``EstimatorInputs``, what arrived since the last control
cycle, handed to ``StateEstimator.step``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np


@dataclass(frozen=True)
class AttitudeSample:
    """Body roll, pitch, yaw (ZYX: R_world_body = Rz(yaw) Ry(pitch) Rx(roll)), radians.

    Yaw is counter-clockwise from east (REP-103); positive pitch is nose down (rotation about body +y).
    Unchecked here; the estimator rejects and counts non-finite or out-of-range values.
    """

    stamp_ns: int
    roll_rad: float
    pitch_rad: float
    yaw_rad: float


@dataclass(frozen=True)
class ImuSample:
    """Angular rate and specific force in the body frame at ``stamp_ns``.

    ``accel_mps2`` is the specific force f = Rᵀ(a − g): a vehicle at rest reads about +9.81 m/s² on z.
    Values are not checked here (a decoder must never crash on a bad frame); the estimator checks them
    and counts a bad sample as a rejected input.
    """

    stamp_ns: int
    gyro_radps: np.ndarray  # (3,)
    accel_mps2: np.ndarray  # (3,)


@dataclass(frozen=True)
class TrackSpeeds:
    """Left and right track speeds, m/s, positive forward. These are belt speeds: on slip they differ
    from the ground speed, which is why the estimator weights them less in turns."""

    stamp_ns: int
    left_mps: float
    right_mps: float


class FixType(IntEnum):
    """NMEA GGA fix quality. Values 3 (PPS), 6 (dead reckoning), 7 (manual) and 8 (simulation) exist in
    the standard but are never a position measurement; the estimator treats them as no fix."""

    NO_FIX = 0
    GPS = 1
    DGPS = 2
    PPS = 3
    RTK_FIXED = 4
    RTK_FLOAT = 5
    DEAD_RECKONING = 6
    MANUAL = 7
    SIMULATION = 8


@dataclass(frozen=True)
class GnssFix:
    """WGS84 position of the antenna with the receiver's own quality figures.

    ``horizontal_std_m`` is the receiver's 1σ horizontal accuracy; without a fix (``fix_type`` 0) the
    position fields may be NaN. Unchecked here; the estimator rejects and counts malformed fixes.
    """

    stamp_ns: int
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    horizontal_std_m: float
    fix_type: int
    satellites: int
    hdop: float
    velocity_east_mps: float = float("nan")  # the receiver's horizontal velocity (NaN: not reported)
    velocity_north_mps: float = float("nan")

    @property
    def ground_speed_mps(self) -> float:
        """|(velocity_east_mps, velocity_north_mps)|; NaN where the receiver reports no velocity."""
        return math.hypot(float(self.velocity_east_mps), float(self.velocity_north_mps))

    @property
    def course_over_ground_rad(self) -> float:
        """Direction of the ground velocity, counter-clockwise from east like the yaw (NaN: no velocity).
        Meaningful only when moving: the estimator uses it as a heading above ``cog_min_speed_mps``."""
        ve, vn = float(self.velocity_east_mps), float(self.velocity_north_mps)
        if not (math.isfinite(ve) and math.isfinite(vn)) or (ve == 0.0 and vn == 0.0):
            return float("nan")
        return math.atan2(vn, ve)


@dataclass(frozen=True)
class HeadingSample:
    """A GNSS true heading (dual-antenna receiver: NMEA HDT or THS) as a world-frame yaw: counter-clockwise
    from the world frame's east, the meridian convergence already applied by the decoder (vehicle/gnss/).

    ``std_rad`` is its 1σ. Unchecked here; the estimator rejects and counts non-finite or out-of-range
    values."""

    stamp_ns: int
    yaw_rad: float
    std_rad: float


@dataclass(frozen=True)
class EstimatorInputs:
    """``None`` means nothing of that kind arrived this cycle (normal: odometry comes every second
    cycle, GNSS every tenth); it is not an error. ``imu`` may hold zero, one or several samples."""

    imu: list[ImuSample] = field(default_factory=list)
    attitude: AttitudeSample | None = None
    odometry: TrackSpeeds | None = None
    gnss: GnssFix | None = None
    heading: HeadingSample | None = None
