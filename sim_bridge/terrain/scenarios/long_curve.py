"""`long_curve`: a long smooth curve on a road bed raised above both sides (paper §5.3.2).

The bed is ROAD_HALF_WIDTH_M wide each side of the route and BED_HEIGHT_M above the surroundings,
with steep embankments (run EMBANKMENT_RUN_M for the full drop, ≈ 40°): leaving the bed is a
rollover risk, so deviation from the reference dominates a human's choice here.
"""

from __future__ import annotations

import numpy as np

from sim_bridge.terrain.scenario import Scenario, TerrainClass
from sim_bridge.terrain.scenarios.build import finish
from sim_bridge.terrain.scenarios.grid import ScenarioGrid
from sim_bridge.terrain.shapes import arc, polyline_distance, smooth, smoothstep

CURVE_RADIUS_M = 90.0
ROAD_HALF_WIDTH_M = 3.0
BED_HEIGHT_M = 1.0
EMBANKMENT_RUN_M = 1.2


def generate(extent_m: float = 320.0, cell_m: float = 0.2, seed: int = 0) -> Scenario:
    g = ScenarioGrid(extent_m, cell_m, np.random.default_rng([seed, 3]))
    s = extent_m / 320.0  # the layout below is drawn for 320 m and scales with the extent
    r = CURVE_RADIUS_M * s
    x0, y0 = 20.0 * s, 30.0 * s
    x1 = x0 + 60.0 * s
    route = np.concatenate([
        [[x0, y0]],
        arc((x1, y0 + r), r, -np.pi / 2, 0.0),
        [[x1 + r, extent_m - 20.0 * s]],
    ])
    h = g.desert()
    d = polyline_distance(route, g.x, g.y, cell_m)
    bed_top = smooth(h, 6.0, cell_m) + BED_HEIGHT_M
    bed = 1.0 - smoothstep((d - ROAD_HALF_WIDTH_M) / EMBANKMENT_RUN_M)
    h = h * (1 - bed) + bed_top * bed
    classes = np.where(d <= ROAD_HALF_WIDTH_M + EMBANKMENT_RUN_M + 1.0, TerrainClass.LONG_CURVE, TerrainClass.BASE)
    return finish("long_curve", g, h, classes.astype(np.uint8), route, seed, "long curve on a raised road bed", 3)
