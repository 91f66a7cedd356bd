"""Loading a global route from a file: GPX or CSV by extension, checked before anything moves.

``load_route`` refuses, with a ``RouteFileError`` naming the file and (CSV) the line or (GPX) the
point: a missing or unreadable file, malformed GPX/CSV, no points, fewer than 2 distinct points, a
non-numeric or non-finite coordinate, a latitude outside ±90° or a longitude outside ±180°, two
consecutive points more than ``max_segment_m`` apart (default 1 km: likely a typo), a point more
than ``max_origin_distance_m`` from the frame's origin. Consecutive exact duplicates are removed and
counted (``GlobalRoute.duplicates_removed``).
"""

from __future__ import annotations

from pathlib import Path

from foundation.geo.local_utm import LocalUtmFrame
from planning.route.csv_format import read_csv_points
from planning.route.global_route import DEFAULT_MAX_ORIGIN_DISTANCE_M, DEFAULT_MAX_SEGMENT_M, GlobalRoute
from planning.route.gpx_format import read_gpx_points, write_gpx
from planning.route.route_checks import RouteFileError, RoutePointError

READERS = {".gpx": read_gpx_points, ".csv": read_csv_points}

__all__ = ["DEFAULT_MAX_SEGMENT_M", "load_route", "write_gpx"]


def load_route(path: str | Path, frame: LocalUtmFrame | None = None, max_segment_m: float = DEFAULT_MAX_SEGMENT_M,
               max_origin_distance_m: float = DEFAULT_MAX_ORIGIN_DISTANCE_M) -> GlobalRoute:
    """The route in ``path`` (.gpx or .csv), projected into ``frame`` (None: a frame at the first point)."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise RouteFileError(path, f"unknown route file type {path.suffix!r}; expected one of {', '.join(READERS)}")
    if not path.is_file():
        raise RouteFileError(path, "no such file" if not path.exists() else "not a regular file")
    try:
        points = reader(path)
    except OSError as e:
        raise RouteFileError(path, f"cannot be read: {e.strerror or e}") from None
    try:
        return GlobalRoute.from_latlon(points.latitude_deg, points.longitude_deg, frame, points.name,
                                       max_segment_m, max_origin_distance_m)
    except RoutePointError as e:
        if e.index is None:
            raise RouteFileError(path, str(e)) from None
        raise RouteFileError(path, f"{points.labels[e.index]}: {e}" if points.lines[e.index] is None else str(e),
                             points.lines[e.index]) from None
