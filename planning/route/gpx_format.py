"""GPX 1.0/1.1 through gpxpy: which points make the route, and writing a route back out.

Points, in order of preference: the route (<rte>) if the file has one with points, else the track
(<trk>, its segments joined in order), else the waypoints (<wpt>). Two or more routes (or, with no
route, two or more tracks) with points are refused as ambiguous: the vehicle must not guess.
"""

from __future__ import annotations

from pathlib import Path

import gpxpy
import gpxpy.gpx

from foundation.output_file import atomic_write_text
from planning.route.global_route import GlobalRoute
from planning.route.route_checks import RouteFileError, RoutePoints


def read_gpx_points(path: Path) -> RoutePoints:
    try:
        with open(path, "rb") as f:
            gpx = gpxpy.parse(f)
    except gpxpy.gpx.GPXException as e:  # includes GPXXMLSyntaxException; gpxpy names the line for XML errors
        raise RouteFileError(path, f"not a readable GPX file: {e}") from None
    except (UnicodeDecodeError, ValueError) as e:
        raise RouteFileError(path, f"not a readable GPX file: {e}") from None

    routes = [r for r in gpx.routes if r.points]
    tracks = [t for t in gpx.tracks if any(s.points for s in t.segments)]
    if len(routes) > 1:
        raise RouteFileError(path, f"holds {len(routes)} routes with points ({_names(routes)}); keep one")
    if routes:
        r = routes[0]
        out = RoutePoints(r.name or gpx.name or path.stem)
        for i, p in enumerate(r.points, 1):
            out.append(p.latitude, p.longitude, f"route point {i}")
        return out
    if len(tracks) > 1:
        raise RouteFileError(path, f"holds no route and {len(tracks)} tracks with points ({_names(tracks)}); keep one")
    if tracks:
        t = tracks[0]
        out = RoutePoints(t.name or gpx.name or path.stem)
        for i, p in enumerate((p for s in t.segments for p in s.points), 1):
            out.append(p.latitude, p.longitude, f"track point {i}")
        return out
    out = RoutePoints(gpx.name or path.stem)
    for i, p in enumerate(gpx.waypoints, 1):
        out.append(p.latitude, p.longitude, f"waypoint {i}")
    if not len(out):
        raise RouteFileError(path, "holds no points (no <rte>, <trk> or <wpt> with coordinates)")
    return out


def write_gpx(route: GlobalRoute, path: str | Path) -> Path:
    """Write ``route`` as a GPX 1.1 file with one <rte>; returns the path.

    Written to a temporary file beside ``path`` and renamed over it, so a reader never sees half a file.
    Coordinates keep full float precision (gpxpy writes repr)."""
    path = Path(path)
    gpx = gpxpy.gpx.GPX()
    rte = gpxpy.gpx.GPXRoute(name=route.name)
    for lat, lon in zip(route.latitude_deg.tolist(), route.longitude_deg.tolist()):
        rte.points.append(gpxpy.gpx.GPXRoutePoint(lat, lon))
    gpx.routes.append(rte)
    return atomic_write_text(path, gpx.to_xml(version="1.1"))


def _names(items) -> str:
    return ", ".join(repr(x.name) if x.name else "unnamed" for x in items)
