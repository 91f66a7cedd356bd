"""True bearings (NMEA: degrees clockwise from true north) <-> world-frame yaw (radians counter-clockwise
from the world frame's east, docs/design.md §4).

The world frame is the UTM grid, whose north is not true north away from the zone's central meridian:
the two differ by the meridian convergence, about (λ − λ0)·sin φ — 1.03° at the simulator's origin
(40.05° N, 94.6° E, 1.6° east of zone 46's meridian). A course or heading taken as a grid bearing would
be off by that much, ten times the INS yaw's noise, so the convergence is applied here, at the boundary.
It is measured, not approximated: the grid direction of a step along the true meridian, through the
frame's own projection (pyproj), cached per 0.001° (the convergence changes by 1e-5 rad across such a
cell).
"""

from __future__ import annotations

import math
from functools import lru_cache

_STEP_DEG = 1e-5  # about 1.1 m along the meridian
_CELL_DEG = 1e-3


class GridNorth:
    """The world-frame yaw of true north, and bearing conversions, for one ``LocalUtmFrame``."""

    def __init__(self, frame):
        self.frame = frame
        self._north_yaw_cell = lru_cache(maxsize=256)(self._north_yaw_at)

    def _north_yaw_at(self, lat_cell: int, lon_cell: int) -> float:
        lat, lon = lat_cell * _CELL_DEG, lon_cell * _CELL_DEG
        x0, y0 = self.frame.from_latlon(lat - 0.5 * _STEP_DEG, lon)
        x1, y1 = self.frame.from_latlon(lat + 0.5 * _STEP_DEG, lon)
        return math.atan2(float(y1 - y0), float(x1 - x0))

    def north_yaw_rad(self, lat_deg: float, lon_deg: float) -> float:
        """The yaw of true north at (lat, lon): π/2 on the central meridian, π/2 + convergence elsewhere."""
        return self._north_yaw_cell(round(lat_deg / _CELL_DEG), round(lon_deg / _CELL_DEG))

    def yaw_from_bearing(self, bearing_deg: float, lat_deg: float, lon_deg: float) -> float:
        """World yaw (wrapped to (−π, π]) of a true bearing at (lat, lon)."""
        yaw = self.north_yaw_rad(lat_deg, lon_deg) - math.radians(bearing_deg)
        return math.atan2(math.sin(yaw), math.cos(yaw))

    def bearing_from_yaw(self, yaw_rad: float, lat_deg: float, lon_deg: float) -> float:
        """True bearing in [0, 360) degrees of a world yaw at (lat, lon)."""
        return math.degrees(self.north_yaw_rad(lat_deg, lon_deg) - yaw_rad) % 360.0
