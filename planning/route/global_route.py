"""The global route the vehicle follows: WGS84 points and the same points in the local UTM frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from foundation.geo.local_utm import LocalUtmFrame
from planning.route.route_checks import (
    RoutePointError,
    check_coordinates,
    check_distinct,
    check_near_origin,
    check_segments,
    without_repeats,
)

DEFAULT_MAX_SEGMENT_M = 1000.0
DEFAULT_MAX_ORIGIN_DISTANCE_M = 100_000.0


@dataclass(frozen=True)
class GlobalRoute:
    """``latitude_deg``, ``longitude_deg``: (N,) float64, N ≥ 2, no two consecutive points equal.
    ``xy_m``: (N, 2) float64 (x east, y north) in ``frame``. ``duplicates_removed``: consecutive
    repeated points dropped while loading."""

    name: str
    latitude_deg: np.ndarray
    longitude_deg: np.ndarray
    xy_m: np.ndarray
    frame: LocalUtmFrame
    duplicates_removed: int = 0

    @property
    def length_m(self) -> float:
        """Polyline length in the local frame (m)."""
        return float(np.sum(np.hypot(*np.diff(self.xy_m, axis=0).T)))

    @classmethod
    def from_latlon(cls, latitude_deg, longitude_deg, frame: LocalUtmFrame | None = None, name: str = "route",
                    max_segment_m: float = DEFAULT_MAX_SEGMENT_M,
                    max_origin_distance_m: float = DEFAULT_MAX_ORIGIN_DISTANCE_M) -> "GlobalRoute":
        """Checked (route_checks) and projected; ``frame`` None = a frame at the first point.

        Raises ``RoutePointError`` (a ValueError; ``.index`` = the 0-based input point, None for the
        route as a whole) naming what is wrong."""
        lat = np.asarray(latitude_deg, dtype=np.float64).ravel()
        lon = np.asarray(longitude_deg, dtype=np.float64).ravel()
        if lat.shape != lon.shape:
            raise RoutePointError(None, f"{len(lat)} latitudes but {len(lon)} longitudes")
        check_coordinates(lat.tolist(), lon.tolist())
        keep = without_repeats(lat, lon)
        check_distinct(len(keep))
        lat_k, lon_k = lat[keep], lon[keep]
        try:
            check_segments(lat_k, lon_k, max_segment_m)
        except RoutePointError as e:
            raise RoutePointError(int(keep[e.index]), str(e)) from None
        if frame is None:
            try:
                frame = LocalUtmFrame(float(lat_k[0]), float(lon_k[0]))
            except ValueError as e:
                raise RoutePointError(0, f"cannot make a local frame here: {e}") from None
        try:
            check_near_origin(lat_k, lon_k, frame.origin_lat_deg, frame.origin_lon_deg, max_origin_distance_m)
        except RoutePointError as e:
            raise RoutePointError(int(keep[e.index]), str(e)) from None
        x, y = frame.from_latlon(lat_k, lon_k)
        for a in (lat_k, lon_k):
            a.setflags(write=False)
        xy = np.stack([x, y], axis=1)
        xy.setflags(write=False)
        return cls(name, lat_k, lon_k, xy, frame, len(lat) - len(keep))

    @classmethod
    def from_local_xy(cls, xy_m, frame: LocalUtmFrame, name: str = "route",
                      max_segment_m: float = DEFAULT_MAX_SEGMENT_M) -> "GlobalRoute":
        """A route given in the local frame (e.g. a simulator scenario's ``route_xy_m``), with its WGS84 points."""
        xy = np.asarray(xy_m, dtype=np.float64)
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise RoutePointError(None, f"xy_m must be an N × 2 array, got shape {xy.shape}")
        if not np.all(np.isfinite(xy)):
            raise RoutePointError(int(np.argmax(~np.isfinite(xy).all(axis=1))), "non-finite local coordinate")
        lat, lon = frame.to_latlon(xy[:, 0], xy[:, 1])
        return cls.from_latlon(lat, lon, frame, name, max_segment_m)
