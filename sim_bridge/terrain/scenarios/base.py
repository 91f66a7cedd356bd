"""`base`: a straight, mostly flat desert track (paper §5.3.1, "Base (Straight)")."""

from __future__ import annotations

import numpy as np

from sim_bridge.terrain.scenario import Scenario, TerrainClass
from sim_bridge.terrain.scenarios.build import finish
from sim_bridge.terrain.scenarios.grid import ScenarioGrid
from sim_bridge.terrain.shapes import polyline_distance, smooth, smoothstep

TRACK_HALF_WIDTH_M = 3.0


def generate(extent_m: float = 320.0, cell_m: float = 0.2, seed: int = 0) -> Scenario:
    g = ScenarioGrid(extent_m, cell_m, np.random.default_rng([seed, 0]))
    c, margin = g.center_m, 20.0
    route = np.array([[margin, c], [extent_m - margin, c]])
    h = g.desert(dune_amplitude_m=0.25)
    # The track: a graded corridor, smoothed toward the low-passed background, with light wear.
    d = polyline_distance(route, g.x, g.y, cell_m)
    graded = smooth(h, 3.0, cell_m) + g.noise(0.4, 2.0) * 0.01
    blend = 1.0 - smoothstep((d - TRACK_HALF_WIDTH_M) / 2.0)
    h = h * (1 - blend) + graded * blend
    classes = np.full(g.shape, TerrainClass.BASE, dtype=np.uint8)
    return finish("base", g, h, classes, route, seed, "straight, mostly flat desert track", 0)
