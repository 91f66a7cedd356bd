"""The checks every route passes before anything moves (file or not).

Order: each coordinate finite and in range (latitude ±90°, longitude ±180°); consecutive exact
duplicates removed (they add no geometry and would make zero-length segments); at least two
distinct points; every segment at most ``max_segment_m`` long, measured on the WGS84 ellipsoid
(pyproj.Geod) — a longer one is most likely a typo in a coordinate; every point within
``max_origin_distance_m`` of the frame's origin (UTM far outside its zone is distorted, and a
route that far away belongs to another frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pyproj import Geod

_GEOD = Geod(ellps="WGS84")


class RoutePointError(ValueError):
    """A check failed at point ``index`` (0-based; None: the route as a whole)."""

    def __init__(self, index: int | None, message: str):
        self.index = index
        super().__init__(message)


def check_coordinates(latitude_deg: list[float], longitude_deg: list[float]) -> None:
    for i, (lat, lon) in enumerate(zip(latitude_deg, longitude_deg)):
        if not (math.isfinite(lat) and math.isfinite(lon)):
            raise RoutePointError(i, f"non-finite coordinate (latitude {lat}, longitude {lon})")
        if not -90.0 <= lat <= 90.0:
            raise RoutePointError(i, f"latitude {lat} is outside [-90, 90] deg")
        if not -180.0 <= lon <= 180.0:
            raise RoutePointError(i, f"longitude {lon} is outside [-180, 180] deg")


def without_repeats(latitude_deg: np.ndarray, longitude_deg: np.ndarray) -> np.ndarray:
    """Indices of the points to keep: every point unless it equals the one before it."""
    repeat = np.zeros(len(latitude_deg), dtype=bool)
    repeat[1:] = (np.diff(latitude_deg) == 0.0) & (np.diff(longitude_deg) == 0.0)
    return np.nonzero(~repeat)[0]


def check_distinct(count: int) -> None:
    if count < 2:
        raise RoutePointError(None, f"a route needs at least 2 distinct points, got {count}")


def segment_lengths_m(latitude_deg: np.ndarray, longitude_deg: np.ndarray) -> np.ndarray:
    """Geodesic length of each segment on the WGS84 ellipsoid (m)."""
    _, _, d = _GEOD.inv(longitude_deg[:-1], latitude_deg[:-1], longitude_deg[1:], latitude_deg[1:])
    return np.atleast_1d(np.asarray(d, dtype=np.float64))


def check_segments(latitude_deg: np.ndarray, longitude_deg: np.ndarray, max_segment_m: float) -> None:
    """Raises at the far end of the first segment longer than ``max_segment_m``."""
    d = segment_lengths_m(latitude_deg, longitude_deg)
    long_ = np.nonzero(d > max_segment_m)[0]
    if len(long_):
        k = int(long_[0])
        raise RoutePointError(k + 1, f"{d[k]:.1f} m from the point before it, more than max_segment_m = "
                                     f"{max_segment_m:g} m (a typo in a coordinate?)")


def check_near_origin(latitude_deg: np.ndarray, longitude_deg: np.ndarray, origin_lat_deg: float,
                      origin_lon_deg: float, max_origin_distance_m: float) -> None:
    n = len(latitude_deg)
    _, _, d = _GEOD.inv(np.full(n, origin_lon_deg), np.full(n, origin_lat_deg), longitude_deg, latitude_deg)
    far = np.nonzero(np.asarray(d) > max_origin_distance_m)[0]
    if len(far):
        k = int(far[0])
        raise RoutePointError(k, f"{float(np.asarray(d)[k]) / 1000:.1f} km from the local frame's origin "
                                 f"({origin_lat_deg}, {origin_lon_deg}), more than max_origin_distance_m = "
                                 f"{max_origin_distance_m:g} m")


class RouteFileError(ValueError):
    """A route file cannot be used. The message names the file and, where it applies, the line (CSV) or
    the point (GPX: "route point 3", 1-based). ``path`` and ``line`` (None where no line applies) are kept."""

    def __init__(self, path: str | Path, message: str, line: int | None = None):
        self.path = str(path)
        self.line = line
        where = f"{self.path}, line {line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


@dataclass
class RoutePoints:
    name: str
    latitude_deg: list[float] = field(default_factory=list)
    longitude_deg: list[float] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)  # "line 7", "route point 3", … (1-based)
    lines: list[int | None] = field(default_factory=list)  # file line of the point; None for GPX

    def append(self, latitude_deg: float, longitude_deg: float, label: str, line: int | None = None) -> None:
        self.latitude_deg.append(latitude_deg)
        self.longitude_deg.append(longitude_deg)
        self.labels.append(label)
        self.lines.append(line)

    def __len__(self) -> int:
        return len(self.latitude_deg)
