"""`undulate`: dune-like waves across the route (paper §5.3.3).

Asymmetric dunes (gentle windward face, steeper lee face) of wavelength WAVELENGTH_M cross the
route; their amplitude falls from ROUTE_AMPLITUDE_M on the route to SIDE_AMPLITUDE_M at
SIDE_OFFSET_M to the south, so there is a line of lower height variation beside the route.
"""

from __future__ import annotations

import numpy as np

from sim_bridge.terrain.scenario import Scenario, TerrainClass
from sim_bridge.terrain.scenarios.build import finish
from sim_bridge.terrain.scenarios.grid import ScenarioGrid
from sim_bridge.terrain.shapes import smoothstep

WAVELENGTH_M = 24.0
ROUTE_AMPLITUDE_M = 1.2
SIDE_AMPLITUDE_M = 0.35
SIDE_OFFSET_M = 14.0
FIELD_HALF_LENGTH_M = 100.0


def generate(extent_m: float = 320.0, cell_m: float = 0.2, seed: int = 0) -> Scenario:
    g = ScenarioGrid(extent_m, cell_m, np.random.default_rng([seed, 4]))
    c, margin = g.center_m, 20.0
    route = np.array([[margin, c], [extent_m - margin, c]])
    # Phase warped by low-frequency noise so crests are not perfectly straight.
    warp = g.noise(30.0, 150.0, exponent=2.0) * 3.0
    phase = 2 * np.pi * (g.xx + warp) / WAVELENGTH_M
    wave = np.sin(phase) + 0.3 * np.sin(2 * phase)  # skewed profile: steeper lee side
    wave = wave / np.abs(wave).max()
    lateral = smoothstep((c - g.yy) / SIDE_OFFSET_M)
    amplitude = ROUTE_AMPLITUDE_M + (SIDE_AMPLITUDE_M - ROUTE_AMPLITUDE_M) * lateral
    in_field = 1.0 - smoothstep((np.abs(g.xx - c) - FIELD_HALF_LENGTH_M) / 10.0)
    h = g.desert() + amplitude * wave * in_field
    classes = np.where(in_field > 0.5, TerrainClass.UNDULATE, TerrainClass.BASE).astype(np.uint8)
    return finish("undulate", g, h, classes, route, seed, "dune waves, calmer line 14 m to the south", 4)
