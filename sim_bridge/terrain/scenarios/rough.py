"""`rough`: patches of high-frequency roughness with smoother corridors between them (paper §5.3.3).

Patches are where a smooth random field exceeds a threshold; a winding smooth corridor
(CORRIDOR_HALF_WIDTH_M) runs beside the route, so the route itself crosses rough patches while a
roughness-averse driver can stay smooth at the price of deviation.

The texture is rough ground a tracked vehicle can still drive (`ROUGH_AMPLITUDE_M` standard deviation,
wavelengths `TEXTURE_WAVELENGTHS_M`): local slopes ~19° median / 36° p95, height differences over 2 m
(the scale of the track's contact) 0.22 m p95 — below the vehicle's 0.35 m ground clearance, and a
mean cell variance of ~0.5 of the cost scale (J_r 0.01 m²), so a roughness-averse driver feels it.
Rougher texture (0.18 m over 0.25–1.5 m: 38° median slopes, 0.5 m steps over 2 m) is a boulder field
the simulated vehicle beaches on under either planner; `tests/terrain/test_scenarios.py` checks these
figures against the vehicle's geometry.
"""

from __future__ import annotations

import numpy as np

from sim_bridge.terrain.scenario import Scenario, TerrainClass
from sim_bridge.terrain.scenarios.build import finish
from sim_bridge.terrain.scenarios.grid import ScenarioGrid
from sim_bridge.terrain.shapes import polyline_distance, smoothstep

ROUGH_AMPLITUDE_M = 0.08
TEXTURE_WAVELENGTHS_M = (0.4, 2.0)  # 0.4 m: two cells of the 0.2 m heightmap (its Nyquist limit)
CORRIDOR_HALF_WIDTH_M = 2.5
CORRIDOR_SWING_M = 9.0
CORRIDOR_WAVELENGTH_M = 70.0


def generate(extent_m: float = 320.0, cell_m: float = 0.2, seed: int = 0) -> Scenario:
    g = ScenarioGrid(extent_m, cell_m, np.random.default_rng([seed, 5]))
    c, margin = g.center_m, 20.0
    route = np.array([[margin, c], [extent_m - margin, c]])
    patch_field = g.noise(15.0, 60.0, exponent=2.0)
    patches = smoothstep((patch_field + 0.3) / 0.4)  # ~ 60 % of the area is rough
    xs = np.linspace(0.0, extent_m, 200)
    corridor = np.stack([xs, c + CORRIDOR_SWING_M * np.sin(2 * np.pi * xs / CORRIDOR_WAVELENGTH_M)], axis=1)
    d = polyline_distance(corridor, g.x, g.y, cell_m)
    patches = patches * smoothstep((d - CORRIDOR_HALF_WIDTH_M) / 1.5)
    texture = g.noise(*TEXTURE_WAVELENGTHS_M, exponent=1.0) * ROUGH_AMPLITUDE_M
    h = g.desert() + texture * patches
    classes = np.where(patches > 0.5, TerrainClass.ROUGH, TerrainClass.BASE).astype(np.uint8)
    return finish("rough", g, h, classes, route, seed, "rough patches, winding smooth corridor", 5)
