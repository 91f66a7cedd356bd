"""Turn a scenario name or a DEM file path (plus options) into a Scenario — the one path `offroad sim` and
`offroad demo` share for ``--scenario``, ``--dem-cell-size``, ``--route``, ``--start``, ``--origin`` — and
check a DEM route's side slope against the planner's roll limit before the drive (``--force-route``)."""

from __future__ import annotations

import numpy as np

from sim_bridge.sim_config import TerrainConfig
from sim_bridge.terrain.dem_loader import is_dem_path, load_dem_scenario
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.terrain.route_stretch import route_stretch
from sim_bridge.terrain.scenario import Scenario, StartPose
from sim_bridge.terrain.side_slope import side_slope_report


def parse_route(text: str) -> np.ndarray:
    """'x,y;x,y;...' in local metres -> (K, 2) array; a clear error for anything else. A point repeating
    the one before it is dropped (as in a route file); NaN or infinite coordinates are refused."""
    try:
        points = [tuple(float(v) for v in p.split(",")) for p in text.split(";") if p.strip()]
    except ValueError:
        raise ValueError(f"route {text!r}: expected 'x,y;x,y;...' in metres") from None
    if any(len(p) != 2 for p in points):
        raise ValueError(f"route {text!r}: needs at least two 'x,y' points")
    bad = next((p for p in points if not all(np.isfinite(p))), None)
    if bad is not None:
        raise ValueError(f"route {text!r}: point {bad[0]},{bad[1]} is not a finite 'x,y' in metres")
    distinct = [p for k, p in enumerate(points) if k == 0 or p != points[k - 1]]
    if len(distinct) < 2:
        raise ValueError(f"route {text!r}: needs at least two distinct 'x,y' points")
    return np.array(distinct, dtype=np.float64)


def parse_start(text: str) -> StartPose:
    """'x,y,yaw_deg' -> StartPose."""
    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"start {text!r}: expected 'x,y,yaw_deg'") from None
    if not all(np.isfinite((x, y, yaw))):
        raise ValueError(f"start {text!r}: x, y and yaw_deg must be finite numbers")
    return StartPose(x, y, float(np.deg2rad(yaw)))


def parse_origin(text: str) -> tuple[float, float]:
    """'lat,lon' in degrees -> (lat, lon); a clear error for anything else."""
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--origin {text!r}: expected 'lat,lon' in degrees") from None
    if not (np.isfinite(lat) and np.isfinite(lon) and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise ValueError(f"--origin {text!r}: lat must be in [-90, 90] and lon in [-180, 180] degrees")
    return lat, lon


class RouteSideSlopeError(ValueError):
    """A DEM route whose side slope exceeds the planner's roll limit, refused before the drive."""


def check_route_side_slope(scenario: Scenario, track_gauge_m: float, max_roll_deg: float,
                           force: bool = False) -> str | None:
    """For a DEM scenario (the user's own terrain): RouteSideSlopeError naming where and how steep the route's
    side slope exceeds ``max_roll_deg`` (sim_bridge/terrain/side_slope.py), unless ``force``; then that line is
    returned, to be printed before the drive. None where the route stays within the limit, and for the
    built-in scenarios (their routes are part of their design)."""
    if "placement" not in scenario.metadata:
        return None
    report = side_slope_report(scenario.heightmap, scenario.route_xy_m, track_gauge_m, max_roll_deg)
    if report is not None and not force:
        raise RouteSideSlopeError(f"{scenario.name}: {report}; choose another --route, or pass --force-route to "
                                  f"drive it anyway")
    return report


def load_scenario(name: str, terrain: TerrainConfig, seed: int = 0, route: str | None = None,
                  start: str | None = None, dem_cell_m: float | None = None,
                  origin_latlon: tuple[float, float] | None = None) -> Scenario:
    if is_dem_path(name):
        scenario = load_dem_scenario(name, terrain.cell_m, terrain.extent_m, dem_cell_m,
                                     parse_route(route) if route else None, parse_start(start) if start else None,
                                     origin_latlon, seed)
    elif route or start or dem_cell_m is not None:
        raise ValueError("--route, --start and --dem-cell-size apply to DEM files only; "
                         f"{name!r} is a built-in scenario with its own route")
    else:
        scenario = make_scenario(name, seed=seed, extent_m=terrain.extent_m, cell_m=terrain.cell_m)
    if terrain.stretch_m is None:
        return scenario
    return route_stretch(scenario, terrain.stretch_m, terrain.stretch_margin_m)
