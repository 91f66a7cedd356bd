"""Input checks: each returns ``None`` for a usable sample, else a short reason naming what was wrong.

A rejected sample is counted and never used (docs/design.md §4); nothing here raises on bad values, so a
malformed decoder output cannot crash the control loop.
"""

from __future__ import annotations

import math

import numpy as np

from vehicle.estimation.estimator_config import EstimatorConfig
from vehicle.estimation.estimator_inputs import AttitudeSample, GnssFix, HeadingSample, ImuSample, TrackSpeeds


def _finite(value) -> bool:
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) \
        and math.isfinite(value)


def stamp_problem(stamp_ns) -> str | None:
    if not isinstance(stamp_ns, (int, np.integer)) or isinstance(stamp_ns, bool):
        return f"stamp_ns {stamp_ns!r} is not an integer"
    return None


def _vector3(value, name: str, limit: float) -> tuple[np.ndarray | None, str | None]:
    if type(value) is np.ndarray and value.shape == (3,) and value.dtype == np.float64:
        a, b, c = value.tolist()  # the decoder's own arrays: three floats, checked without numpy reductions
        if math.isfinite(a) and math.isfinite(b) and math.isfinite(c) \
                and abs(a) <= limit and abs(b) <= limit and abs(c) <= limit:
            return value, None
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None, f"{name} {value!r} is not numeric"
    if v.shape != (3,):
        return None, f"{name} must have shape (3,), got {v.shape}"
    if not np.all(np.isfinite(v)):
        return None, f"{name} is not finite: {v.tolist()}"
    if np.any(np.abs(v) > limit):
        return None, f"{name} {v.tolist()} exceeds ±{limit}"
    return v, None


def imu_problem(s: ImuSample, cfg: EstimatorConfig) -> tuple[np.ndarray | None, str | None]:
    """(gyro as a float array, None) if usable, else (None, reason). The accelerometer is checked too:
    an IMU reporting garbage on one sensor is not trusted on the other."""
    if (p := stamp_problem(s.stamp_ns)) is not None:
        return None, f"imu {p}"
    gyro, p = _vector3(s.gyro_radps, "imu gyro_radps", cfg.max_gyro_radps)
    if p is not None:
        return None, p
    _, p = _vector3(s.accel_mps2, "imu accel_mps2", cfg.max_accel_mps2)
    if p is not None:
        return None, p
    return gyro, None


def attitude_problem(s: AttitudeSample, cfg: EstimatorConfig) -> str | None:
    if (p := stamp_problem(s.stamp_ns)) is not None:
        return f"attitude {p}"
    for name in ("roll_rad", "pitch_rad", "yaw_rad"):
        if not _finite(getattr(s, name)):
            return f"attitude {name} {getattr(s, name)!r} is not a finite number"
    if abs(s.roll_rad) > cfg.max_tilt_rad or abs(s.pitch_rad) > cfg.max_tilt_rad:
        return f"attitude roll {s.roll_rad:.3f} / pitch {s.pitch_rad:.3f} rad exceeds ±{cfg.max_tilt_rad} rad"
    if abs(s.yaw_rad) > 4.0 * math.pi:
        return f"attitude yaw_rad {s.yaw_rad} is outside ±4π"
    return None


def heading_problem(s: HeadingSample) -> str | None:
    """A GNSS heading: a finite yaw within ±4π and a finite, positive std below π."""
    if (p := stamp_problem(s.stamp_ns)) is not None:
        return f"gnss heading {p}"
    if not (_finite(s.yaw_rad) and abs(s.yaw_rad) <= 4.0 * math.pi):
        return f"gnss heading yaw_rad {s.yaw_rad!r} is not a finite number within ±4π"
    if not (_finite(s.std_rad) and 0.0 < s.std_rad < math.pi):
        return f"gnss heading std_rad {s.std_rad!r} is not in (0, π)"
    return None


def odometry_problem(s: TrackSpeeds, cfg: EstimatorConfig) -> str | None:
    if (p := stamp_problem(s.stamp_ns)) is not None:
        return f"odometry {p}"
    for name in ("left_mps", "right_mps"):
        v = getattr(s, name)
        if not _finite(v):
            return f"odometry {name} {v!r} is not a finite number"
        if abs(v) > cfg.max_track_speed_mps:
            return f"odometry {name} {v} exceeds ±{cfg.max_track_speed_mps} m/s"
    return None


def gnss_problem(s: GnssFix) -> str | None:
    """Malformed fixes only (a rejected input). A well-formed fix without a usable position (no fix,
    too few satellites, a fix type not accepted) is not malformed: see ``gnss_usable``."""
    if (p := stamp_problem(s.stamp_ns)) is not None:
        return f"gnss {p}"
    if not isinstance(s.fix_type, (int, np.integer)) or not 0 <= s.fix_type <= 8:
        return f"gnss fix_type {s.fix_type!r} is not an NMEA GGA quality 0..8"
    if not isinstance(s.satellites, (int, np.integer)) or s.satellites < 0:
        return f"gnss satellites {s.satellites!r} is not a non-negative integer"
    if s.fix_type == 0:
        return None  # position fields are allowed to be NaN without a fix
    if not (_finite(s.latitude_deg) and -90.0 <= s.latitude_deg <= 90.0):
        return f"gnss latitude_deg {s.latitude_deg!r} is not in [-90, 90]"
    if not (_finite(s.longitude_deg) and -180.0 <= s.longitude_deg <= 180.0):
        return f"gnss longitude_deg {s.longitude_deg!r} is not in [-180, 180]"
    if not (_finite(s.horizontal_std_m) and 0.0 < s.horizontal_std_m < 1000.0):
        return f"gnss horizontal_std_m {s.horizontal_std_m!r} is not in (0, 1000)"
    if not (_finite(s.hdop) and s.hdop >= 0.0):
        return f"gnss hdop {s.hdop!r} is not a non-negative number"
    return None


def gnss_usable(s: GnssFix, cfg: EstimatorConfig) -> bool:
    """A well-formed fix whose position is a measurement (fix type accepted, enough satellites)."""
    return s.fix_type in cfg.accepted_fix_types and s.satellites >= cfg.min_satellites
