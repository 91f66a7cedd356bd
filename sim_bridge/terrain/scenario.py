"""A driving scenario: terrain, terrain classes, global route, start pose and geographic origin."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from sim_bridge.terrain.heightmap import Heightmap


@dataclass(frozen=True)
class StartPose:
    x_m: float
    y_m: float
    yaw_rad: float  # REP-103: 0 = facing +x (east), counter-clockwise positive


@dataclass(frozen=True)
class Scenario:
    name: str
    heightmap: Heightmap
    classes: np.ndarray  # (ny, nx) uint8 of TerrainClass, same grid as the heightmap
    route_xy_m: np.ndarray  # (K, 2) world polyline, K >= 2
    start: StartPose
    origin_lat_deg: float
    origin_lon_deg: float
    seed: int = 0
    description: str = ""
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.classes.shape != self.heightmap.shape:
            raise ValueError(f"class map shape {self.classes.shape} != heightmap shape {self.heightmap.shape}")
        valid = {int(c) for c in TerrainClass}
        bad = set(np.unique(self.classes).tolist()) - valid
        if bad:
            raise ValueError(f"class map holds unknown terrain classes {sorted(bad)}")
        route = np.asarray(self.route_xy_m, dtype=np.float64)
        if route.ndim != 2 or route.shape[1] != 2 or len(route) < 2:
            raise ValueError(f"route must be a (K>=2, 2) polyline, got shape {route.shape}")
        if not np.all(np.isfinite(route)):
            raise ValueError("route holds non-finite points")
        outside = ~self.heightmap.contains(route[:, 0], route[:, 1])
        if outside.any():
            k = int(np.argmax(outside))
            raise ValueError(f"route point {k} {tuple(route[k])} lies outside the terrain")
        if np.any(np.hypot(*np.diff(route, axis=0).T) <= 0):
            raise ValueError("route holds repeated consecutive points")
        if not self.heightmap.contains(self.start.x_m, self.start.y_m, margin_m=3.0):
            raise ValueError(f"start pose {self.start} lies outside the terrain (3 m margin)")

    @property
    def goal_xy_m(self) -> np.ndarray:
        return np.asarray(self.route_xy_m[-1], dtype=np.float64)

    @property
    def route_length_m(self) -> float:
        return float(np.sum(np.hypot(*np.diff(self.route_xy_m, axis=0).T)))

    def class_at(self, x_m, y_m) -> np.ndarray:
        """Terrain class of the nearest sample at (x, y)."""
        hm = self.heightmap
        i = np.clip(np.rint((np.asarray(x_m) - hm.origin_x_m) / hm.cell_m).astype(int), 0, hm.shape[1] - 1)
        j = np.clip(np.rint((np.asarray(y_m) - hm.origin_y_m) / hm.cell_m).astype(int), 0, hm.shape[0] - 1)
        return self.classes[j, i]


def start_on_route(route_xy_m: np.ndarray) -> StartPose:
    """Start at the route's first point, facing its second."""
    (x0, y0), (x1, y1) = route_xy_m[0], route_xy_m[1]
    return StartPose(float(x0), float(y0), math.atan2(y1 - y0, x1 - x0))


class TerrainClass(IntEnum):
    BASE = 0        # flat track / firm sand
    RAMP = 1        # steep natural slope
    CROSS = 2       # unstructured intersection
    LONG_CURVE = 3  # raised road bed and its embankments
    UNDULATE = 4    # dune waves
    ROUGH = 5       # high-frequency roughness
