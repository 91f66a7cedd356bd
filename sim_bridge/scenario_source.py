"""Turn a scenario name or a DEM file path (plus options) into a Scenario."""

from __future__ import annotations

import numpy as np

from sim_bridge.sim_config import TerrainConfig
from sim_bridge.terrain.dem_loader import is_dem_path, load_dem_scenario
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.terrain.scenario import Scenario, StartPose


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


def load_scenario(name: str, terrain: TerrainConfig, seed: int = 0, route: str | None = None,
                  start: str | None = None, dem_cell_m: float | None = None,
                  origin_latlon: tuple[float, float] | None = None) -> Scenario:
    if is_dem_path(name):
        return load_dem_scenario(name, terrain.cell_m, terrain.extent_m, dem_cell_m,
                                 parse_route(route) if route else None, parse_start(start) if start else None,
                                 origin_latlon, seed)
    if route or start or dem_cell_m is not None:
        raise ValueError("--route, --start and --dem-cell-size apply to DEM files only; "
                         f"{name!r} is a built-in scenario with its own route")
    return make_scenario(name, seed=seed, extent_m=terrain.extent_m, cell_m=terrain.cell_m)
