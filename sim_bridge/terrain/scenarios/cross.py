"""`cross`: an unstructured intersection with a rough centre; the route turns left (paper §5.3.2)."""

from __future__ import annotations

import numpy as np

from sim_bridge.terrain.scenario import Scenario, TerrainClass
from sim_bridge.terrain.scenarios.build import finish
from sim_bridge.terrain.scenarios.grid import ScenarioGrid
from sim_bridge.terrain.shapes import arc, polyline_distance, smooth, smoothstep

TRACK_HALF_WIDTH_M = 3.0
TURN_RADIUS_M = 15.0
ROUGH_RADIUS_M = 12.0
ROUGH_AMPLITUDE_M = 0.15
INTERSECTION_RADIUS_M = 22.0


def generate(extent_m: float = 320.0, cell_m: float = 0.2, seed: int = 0) -> Scenario:
    g = ScenarioGrid(extent_m, cell_m, np.random.default_rng([seed, 2]))
    c, margin, r = g.center_m, 20.0, TURN_RADIUS_M
    # West -> east track and south -> north track cross at (c, c); the route turns left (north).
    route = np.concatenate([
        [[margin, c]],
        arc((c - r, c + r), r, -np.pi / 2, 0.0),
        [[c, extent_m - margin]],
    ])
    h = g.desert()
    ew = np.array([[0.0, c], [extent_m, c]])
    ns = np.array([[c, 0.0], [c, extent_m]])
    d = np.minimum(polyline_distance(ew, g.x, g.y, cell_m), polyline_distance(ns, g.x, g.y, cell_m))
    graded = smooth(h, 3.0, cell_m)
    blend = 1.0 - smoothstep((d - TRACK_HALF_WIDTH_M) / 2.0)
    h = h * (1 - blend) + graded * blend
    r_centre = np.hypot(g.xx - c, g.yy - c)
    rough_mask = 1.0 - smoothstep((r_centre - ROUGH_RADIUS_M) / 3.0)
    h = h + g.noise(0.3, 2.0, exponent=1.0) * ROUGH_AMPLITUDE_M * rough_mask
    classes = np.where(r_centre <= INTERSECTION_RADIUS_M, TerrainClass.CROSS, TerrainClass.BASE).astype(np.uint8)
    return finish("cross", g, h, classes, route, seed, "unstructured intersection, rough centre, left turn", 2)
