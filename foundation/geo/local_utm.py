"""WGS84 lat/lon <-> local UTM metres, through pyproj.

The world frame (docs/design.md §4) is the UTM grid of the zone holding the geographic origin, shifted so
that the origin is (0, 0): x = easting − E0, y = northing − N0, z = ellipsoidal height. Staying on the
UTM grid (not a tangent plane) means a user's UTM route files and ours agree to the millimetre.
"""

from __future__ import annotations

import math

import numpy as np
from pyproj import CRS, Transformer


class LocalUtmFrame:
    """A local Cartesian frame on the UTM grid of ``origin_lat_deg, origin_lon_deg``."""

    def __init__(self, origin_lat_deg: float, origin_lon_deg: float):
        if not (math.isfinite(origin_lat_deg) and -80.0 <= origin_lat_deg <= 84.0):
            raise ValueError(f"origin latitude {origin_lat_deg} is outside UTM coverage [-80, 84] deg")
        if not (math.isfinite(origin_lon_deg) and -180.0 <= origin_lon_deg <= 180.0):
            raise ValueError(f"origin longitude {origin_lon_deg} is outside [-180, 180] deg")
        self.origin_lat_deg = float(origin_lat_deg)
        self.origin_lon_deg = float(origin_lon_deg)
        self.zone = int((origin_lon_deg + 180.0) // 6.0) % 60 + 1
        self.northern = origin_lat_deg >= 0.0
        self.crs = CRS.from_epsg((32600 if self.northern else 32700) + self.zone)
        self._to_utm = Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)
        self._to_geo = Transformer.from_crs(self.crs, "EPSG:4326", always_xy=True)
        self.origin_easting_m, self.origin_northing_m = self._to_utm.transform(origin_lon_deg, origin_lat_deg)

    def to_latlon(self, x_m, y_m):
        """Local metres -> (lat_deg, lon_deg); arrays or scalars."""
        lon, lat = self._to_geo.transform(
            np.asarray(x_m, dtype=np.float64) + self.origin_easting_m,
            np.asarray(y_m, dtype=np.float64) + self.origin_northing_m,
        )
        return lat, lon

    def from_latlon(self, lat_deg, lon_deg):
        """(lat_deg, lon_deg) -> local metres (x east, y north); arrays or scalars."""
        e, n = self._to_utm.transform(np.asarray(lon_deg, dtype=np.float64), np.asarray(lat_deg, dtype=np.float64))
        return e - self.origin_easting_m, n - self.origin_northing_m

    def __repr__(self) -> str:
        hemi = "N" if self.northern else "S"
        return f"LocalUtmFrame(origin=({self.origin_lat_deg:.6f}, {self.origin_lon_deg:.6f}), UTM {self.zone}{hemi})"
