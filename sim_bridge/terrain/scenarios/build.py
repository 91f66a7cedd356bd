"""Assemble a Scenario from a generator's arrays."""

from __future__ import annotations

import numpy as np

from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.scenario import Scenario, start_on_route
from sim_bridge.terrain.scenarios.grid import ScenarioGrid
from sim_bridge.terrain.shapes import densify

# The paper's vehicle was tested in a desert; the default geographic origin is the Kumtag desert
# edge near Dunhuang (40.05 N, 94.60 E). Each scenario sits at its own offset so logs differ.
DESERT_ORIGIN_LAT_DEG = 40.05
DESERT_ORIGIN_LON_DEG = 94.60


def finish(
    name: str, grid: ScenarioGrid, heights: np.ndarray, classes: np.ndarray, route_xy_m: np.ndarray,
    seed: int, description: str, origin_index: int,
) -> Scenario:
    route = densify(np.asarray(route_xy_m, dtype=np.float64), step_m=2.0)
    return Scenario(
        name=name,
        heightmap=Heightmap(np.ascontiguousarray(heights, dtype=np.float32), grid.cell_m),
        classes=np.ascontiguousarray(classes, dtype=np.uint8),
        route_xy_m=route,
        start=start_on_route(route),
        origin_lat_deg=DESERT_ORIGIN_LAT_DEG + 0.01 * origin_index,
        origin_lon_deg=DESERT_ORIGIN_LON_DEG,
        seed=seed,
        description=description,
    )
