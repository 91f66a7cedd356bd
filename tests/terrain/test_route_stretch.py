"""A stretch of a built-in scenario: its route cut to a length on the full-size world's own terrain."""

import numpy as np
import pydantic
import pytest

from sim_bridge.sim_config import SimConfig, TerrainConfig
from sim_bridge.scenario_source import load_scenario
from planning.route.resample import arc_lengths
from sim_bridge.terrain.route_stretch import route_stretch, stretch_span
from sim_bridge.terrain.scenario import TerrainClass


def _own_span(scenario):
    s = arc_lengths(scenario.route_xy_m)
    own = np.flatnonzero(scenario.class_at(*scenario.route_xy_m.T) != TerrainClass.BASE)
    return s[own[0]], s[own[-1]]


def test_the_stretch_is_centred_on_the_ramp_and_keeps_the_worlds_own_heights(builtin_scenarios):
    full = builtin_scenarios["ramp"]
    cut = route_stretch(full, 100.0, 40.0)
    lo, hi = _own_span(full)  # the ramp: 128–152 m along the 280 m route
    start, end = cut.metadata["stretch"]["start_m"], cut.metadata["stretch"]["end_m"]
    assert start == pytest.approx((lo + hi) / 2 - 50.0, abs=1e-3) and end == pytest.approx(start + 100.0, abs=1e-3)
    assert cut.route_length_m == pytest.approx(100.0, abs=1e-9)  # interpolated ends: exactly the length
    hm, big = cut.heightmap, full.heightmap
    i0, j0 = round((hm.origin_x_m - big.origin_x_m) / hm.cell_m), round((hm.origin_y_m - big.origin_y_m) / hm.cell_m)
    ny, nx = hm.shape
    assert np.array_equal(hm.heights_m, big.heights_m[j0:j0 + ny, i0:i0 + nx])  # the same samples, not resampled
    assert np.array_equal(cut.classes, full.classes[j0:j0 + ny, i0:i0 + nx])
    # … at the same world coordinates: the surface under the route is the full world's (rounding of x / cell only)
    np.testing.assert_allclose(hm.height_at(*cut.route_xy_m.T), big.height_at(*cut.route_xy_m.T), atol=1e-9)
    assert hm.contains(*cut.route_xy_m.T, margin_m=40.0 - hm.cell_m).all()  # 40 m kept each side (to a cell)
    assert nx * ny < big.shape[0] * big.shape[1] / 4  # the point: a quarter of the world or less to load
    assert (cut.class_at(*cut.route_xy_m.T) == TerrainClass.RAMP).any()
    (x0, y0), (x1, y1) = cut.route_xy_m[:2]
    assert (cut.start.x_m, cut.start.y_m) == (x0, y0)
    assert cut.start.yaw_rad == pytest.approx(np.arctan2(y1 - y0, x1 - x0))


def test_a_class_over_the_whole_route_centres_the_stretch_on_the_route(builtin_scenarios):
    full = builtin_scenarios["long_curve"]  # the road bed's class covers the whole route
    start, end = stretch_span(full, 100.0)
    assert start == pytest.approx((full.route_length_m - 100.0) / 2) and end == pytest.approx(start + 100.0)


def test_a_route_no_longer_than_the_stretch_is_kept_whole_and_bad_lengths_are_refused(builtin_scenarios):
    full = builtin_scenarios["base"]  # 280 m
    assert route_stretch(full, 300.0, 40.0) is full
    for length, margin in ((0.0, 40.0), (float("nan"), 40.0), (100.0, -1.0)):
        with pytest.raises(ValueError, match="stretch (length|margin) must be a positive number"):
            route_stretch(full, length, margin)
    with pytest.raises(pydantic.ValidationError, match="stretch_m"):
        SimConfig.model_validate({"terrain": {"stretch_m": 5.0}})  # shorter than a plan's reach: refused


def test_load_scenario_cuts_the_stretch_the_terrain_configuration_asks_for():
    terrain = TerrainConfig(extent_m=160.0, stretch_m=60.0, stretch_margin_m=20.0)
    cut = load_scenario("cross", terrain, seed=1)
    whole = load_scenario("cross", TerrainConfig(extent_m=160.0), seed=1)
    assert cut.route_length_m == pytest.approx(60.0, abs=1e-9)
    assert cut.metadata["stretch"]["route_length_m"] == pytest.approx(whole.route_length_m, abs=1e-3)
    lo, hi = _own_span(whole)
    assert cut.metadata["stretch"]["start_m"] == pytest.approx(max(0.0, (lo + hi) / 2 - 30.0), abs=1e-3)
