"""`ramp`: a steep, uneven natural ramp on the route with a gentler line to one side (paper §5.3.1).

The ramp climbs RAMP_RISE_M. Its length grows with the lateral offset to the north: on the route
line it climbs over STEEP_LENGTH_M (peak grade 1.5·rise/length ≈ 30 %) and is bumpy; GENTLE_OFFSET_M
to the north it climbs over GENTLE_LENGTH_M (≈ 12.5 %) and is smooth. A driver who weighs height
cost highly takes the gentle line at the price of deviating from the route.
"""

from __future__ import annotations

import numpy as np

from sim_bridge.terrain.scenario import Scenario, TerrainClass
from sim_bridge.terrain.scenarios.build import finish
from sim_bridge.terrain.scenarios.grid import ScenarioGrid
from sim_bridge.terrain.shapes import smoothstep

RAMP_RISE_M = 5.0
STEEP_LENGTH_M = 25.0
GENTLE_LENGTH_M = 60.0
GENTLE_OFFSET_M = 15.0
BUMP_AMPLITUDE_M = 0.12


def generate(extent_m: float = 320.0, cell_m: float = 0.2, seed: int = 0) -> Scenario:
    g = ScenarioGrid(extent_m, cell_m, np.random.default_rng([seed, 1]))
    c, margin = g.center_m, 20.0
    route = np.array([[margin, c], [extent_m - margin, c]])
    lateral = np.clip((g.yy - c) / GENTLE_OFFSET_M, 0.0, 1.0)
    length = STEEP_LENGTH_M + (GENTLE_LENGTH_M - STEEP_LENGTH_M) * smoothstep(lateral)
    t = (g.xx - (c - length / 2.0)) / length
    ramp = RAMP_RISE_M * smoothstep(t)
    on_slope = (t > 0.0) & (t < 1.0)
    steepness = np.clip(1.0 - lateral, 0.0, 1.0) * on_slope  # 1 on the steep line, 0 on the gentle one
    bumps = g.noise(0.8, 6.0, exponent=1.5) * BUMP_AMPLITUDE_M * steepness
    h = g.desert() + ramp + bumps
    classes = np.where(on_slope, TerrainClass.RAMP, TerrainClass.BASE).astype(np.uint8)
    return finish("ramp", g, h, classes, route, seed, "steep uneven ramp, gentler line 15 m to the north", 1)
