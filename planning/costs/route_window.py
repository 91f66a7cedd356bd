"""The route's nearest-segment lookup kept in the world frame and queried from the moving map frame.

Building a RouteLookup (route_lookup.py: rasterise + distance transform) costs about 1 ms on the map's
extent. The route does not change between planning steps, only the ego does, so this lookup is built
in the world frame over a square window around the ego and reused while the ego stays near the
window's centre; it is rebuilt (centred on the ego) once the ego is more than ``recentre_m`` from the
centre. The window's half size is chosen so that every point a cost can ask for — the map extent
around the ego plus the lookup margin — stays inside it until the rebuild.

``MapFrameRoute`` answers ``query`` in the map frame of one ego pose: points are moved into the world
frame, and the route's direction is turned back into the map frame (distances do not change).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.grid_geometry import GridGeometry
from planning.costs.cost_config import DeviationCostConfig
from planning.costs.route_lookup import RouteLookup, _validated


@dataclass(frozen=True)
class MapFrameRoute:
    lookup: RouteLookup  # world frame
    x_m: float  # ego pose in the world frame: the map frame's origin and x axis
    y_m: float
    yaw_rad: float

    @property
    def fallback(self) -> bool:
        return self.lookup.fallback

    def query(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance_m, route heading in the map frame) at map-frame points."""
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        wx = c * x_m - s * y_m + self.x_m
        wy = s * x_m + c * y_m + self.y_m
        distance, heading = self.lookup.query(wx, wy)
        return distance, heading - self.yaw_rad


class RouteWindowLookup:
    """World-frame route lookups over windows around the ego, rebuilt as it moves (counted in ``builds``)."""

    def __init__(self, route_world_xy: np.ndarray, geometry: GridGeometry,
                 config: DeviationCostConfig = DeviationCostConfig(), recentre_m: float = 25.0):
        self.route = _validated(route_world_xy)
        self.config = config
        corners = np.array([[geometry.x_min_m, geometry.y_min_m], [geometry.x_min_m, geometry.y_max_m],
                            [geometry.x_max_m, geometry.y_min_m], [geometry.x_max_m, geometry.y_max_m]])
        reach = float(np.max(np.linalg.norm(corners, axis=1))) + config.lookup_margin_m
        self.recentre_m = recentre_m
        self.half_size_m = reach + recentre_m  # ego within recentre_m of the centre: its map fits inside
        self.builds = 0
        self._centre: np.ndarray | None = None
        self._lookup: RouteLookup | None = None

    def in_map_frame(self, x_m: float, y_m: float, yaw_rad: float) -> MapFrameRoute:
        """The lookup for the map frame of the ego at (x, y, yaw) in the world frame."""
        ego = np.array([x_m, y_m], dtype=np.float64)
        if not np.all(np.isfinite(ego)) or not np.isfinite(yaw_rad):
            raise ValueError(f"ego pose must be finite, got ({x_m}, {y_m}, {yaw_rad})")
        if self._centre is None or np.max(np.abs(ego - self._centre)) > self.recentre_m:
            h = self.half_size_m
            c = self.config
            self._lookup = RouteLookup.build(self.route, (ego[0] - h, ego[1] - h, ego[0] + h, ego[1] + h),
                                             c.lookup_cell_m, c.refine_segments, c.route_step_m)
            self._centre = ego
            self.builds += 1
        return MapFrameRoute(self._lookup, float(x_m), float(y_m), float(yaw_rad))
