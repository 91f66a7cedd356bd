"""GNSS receiver at 10 Hz: WGS84 lat/lon through the scenario's UTM zone (pyproj), with noise, fix
quality, injectable outages (no fix) and jumps (a multipath-like offset that the receiver still
reports as a good fix — the estimator must reject it)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from foundation.geo.local_utm import LocalUtmFrame
from sim_bridge.sim_config import GnssConfig


class FixQuality(IntEnum):
    """NMEA GGA fix quality values."""

    NO_FIX = 0
    GPS = 1
    DGPS = 2
    RTK_FIXED = 4
    RTK_FLOAT = 5


@dataclass(frozen=True)
class GnssMeasurement:
    stamp_ns: int
    fix: FixQuality
    latitude_deg: float  # NaN without a fix
    longitude_deg: float
    altitude_m: float
    velocity_enu_mps: tuple[float, float, float]
    satellites: int
    hdop: float
    horizontal_std_m: float
    vertical_std_m: float


class Gnss:
    def __init__(self, config: GnssConfig, frame: LocalUtmFrame, rng: np.random.Generator):
        self.config = config
        self.frame = frame
        self._rng = rng

    def _active(self, events, t_s: float):
        return [e for e in events if e.start_s <= t_s < e.start_s + e.duration_s]

    def measure(self, antenna_world_m: np.ndarray, velocity_world_mps: np.ndarray, stamp_ns: int,
                t_s: float) -> GnssMeasurement:
        cfg = self.config
        noise = self._rng.normal(0.0, 1.0, 6)
        if self._active(cfg.outages, t_s):
            nan = float("nan")
            return GnssMeasurement(stamp_ns, FixQuality.NO_FIX, nan, nan, nan, (nan, nan, nan), 0, 99.0, nan, nan)
        x = antenna_world_m[0] + noise[0] * cfg.horizontal_noise_std_m
        y = antenna_world_m[1] + noise[1] * cfg.horizontal_noise_std_m
        z = antenna_world_m[2] + noise[2] * cfg.vertical_noise_std_m
        for jump in self._active(cfg.jumps, t_s):
            x += jump.east_m
            y += jump.north_m
        lat, lon = self.frame.to_latlon(x, y)
        vel = tuple(float(v + n * cfg.velocity_noise_std_mps) for v, n in zip(velocity_world_mps, noise[3:]))
        fix = FixQuality.RTK_FIXED if cfg.horizontal_noise_std_m <= 0.05 else FixQuality.GPS
        return GnssMeasurement(stamp_ns, fix, float(lat), float(lon), float(z), vel, cfg.satellites, cfg.hdop,
                               cfg.horizontal_noise_std_m, cfg.vertical_noise_std_m)
