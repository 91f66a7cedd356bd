"""The six scenario generators: size, determinism, and the feature each one exists for."""

import numpy as np
import pytest

from sim_bridge.terrain.registry import SCENARIO_NAMES, UnknownScenarioError, make_scenario
from sim_bridge.terrain.scenario import TerrainClass


def test_all_six_exist_with_issue_geometry(builtin_scenarios):
    assert set(SCENARIO_NAMES) == {"base", "ramp", "cross", "long_curve", "undulate", "rough"}
    for name, s in builtin_scenarios.items():
        hm = s.heightmap
        assert hm.cell_m <= 0.2, name
        assert hm.size_x_m >= 300 and hm.size_y_m >= 300, name  # 1600 cells × 0.2 m = 320 m
        assert s.classes.shape == hm.shape
        assert hm.contains(*s.route_xy_m.T).all()
        assert s.route_length_m > 200, name
        assert -80 <= s.origin_lat_deg <= 84


def test_seeded_and_deterministic():
    a = make_scenario("rough", seed=3, extent_m=80)
    b = make_scenario("rough", seed=3, extent_m=80)
    c = make_scenario("rough", seed=4, extent_m=80)
    assert np.array_equal(a.heightmap.heights_m, b.heightmap.heights_m)
    assert not np.array_equal(a.heightmap.heights_m, c.heightmap.heights_m)


def test_unknown_scenario_lists_valid_names():
    with pytest.raises(UnknownScenarioError) as err:
        make_scenario("moon")
    for name in SCENARIO_NAMES:
        assert name in str(err.value)


def _grade_along_x(s, y, x0, x1):
    """Steepest grade over 2 m baselines (the vehicle's scale, not the wind ripples')."""
    x = np.arange(x0, x1 + 1e-9, 2.0)
    z = s.heightmap.height_at(x, np.full_like(x, y))
    return np.max(np.abs(np.diff(z) / np.diff(x)))


def test_ramp_is_steep_on_the_route_and_gentler_to_the_north(builtin_scenarios):
    s = builtin_scenarios["ramp"]
    c = 160.0
    steep = _grade_along_x(s, c, c - 40, c + 40)
    gentle = _grade_along_x(s, c + 16, c - 40, c + 40)
    # smoothstep peak grade 1.5·rise/length: 1.5·5/25 = 0.30 on the route, 1.5·5/60 = 0.125 to the north
    # (bumps on the steep line and the desert swell add to both)
    assert steep > 0.27
    assert gentle < 0.22 and gentle < 0.6 * steep
    assert (s.classes == TerrainClass.RAMP).any()
    z = s.heightmap.height_at(np.array([c - 60, c + 60]), np.array([c, c]))
    assert z[1] - z[0] == pytest.approx(5.0, abs=1.0)  # the rise, give or take the desert swell


def test_long_curve_bed_is_raised_above_both_sides(builtin_scenarios):
    s = builtin_scenarios["long_curve"]
    route = s.route_xy_m
    mid = len(route) // 2
    p, q = route[mid], route[mid + 1]
    t = (q - p) / np.hypot(*(q - p))
    n = np.array([-t[1], t[0]])
    on_bed = s.heightmap.height_at(*p)
    left = s.heightmap.height_at(*(p + 7 * n))
    right = s.heightmap.height_at(*(p - 7 * n))
    # BED_HEIGHT_M = 1.0 over the 6 m-smoothed surroundings; the swell adds a few decimetres either way
    assert on_bed - left > 0.5 and on_bed - right > 0.5
    assert s.class_at(*p) == TerrainClass.LONG_CURVE


def test_undulate_waves_are_larger_on_the_route_than_beside_it(builtin_scenarios):
    s = builtin_scenarios["undulate"]
    x = np.linspace(100, 220, 600)
    on_route = np.ptp(s.heightmap.height_at(x, np.full_like(x, 160.0)))
    beside = np.ptp(s.heightmap.height_at(x, np.full_like(x, 160.0 - 16)))
    # amplitude 1.2 m (ptp ≈ 2.4 m) on the route vs 0.35 m (ptp ≈ 0.7 m) 14 m south
    assert on_route > 1.8 and beside < 0.6 * on_route


def _roughness(s, x, y):
    z = s.heightmap.height_at(x, y)
    return np.std(np.diff(z))


def test_rough_route_is_rougher_than_its_corridor(builtin_scenarios):
    from sim_bridge.terrain.scenarios.rough import CORRIDOR_SWING_M, CORRIDOR_WAVELENGTH_M

    s = builtin_scenarios["rough"]
    x = np.arange(20, 300, 0.2)
    on_route = _roughness(s, x, np.full_like(x, 160.0))
    corridor_y = 160.0 + CORRIDOR_SWING_M * np.sin(2 * np.pi * x / CORRIDOR_WAVELENGTH_M)
    in_corridor = _roughness(s, x, corridor_y)
    assert on_route > 2.0 * in_corridor
    assert (s.classes == TerrainClass.ROUGH).mean() > 0.2


def test_rough_patches_are_rough_but_within_what_the_tracked_vehicle_can_drive(builtin_scenarios):
    # On the rough class: the texture must register in the roughness cost (mean variance in 0.6 m cells —
    # 3 × 3 heightmap samples — well above the smooth corridor) yet stay drivable: the height difference
    # over 2 m (the track's contact scale) below the 0.35 m ground clearance at p95, local slopes below
    # the 35° a tracked vehicle climbs at the median.
    from foundation.vehicle_config import VehicleGeometry

    s = builtin_scenarios["rough"]
    h = s.heightmap.heights_m.astype(np.float64)
    cell = s.heightmap.cell_m
    rough = s.classes == TerrainClass.ROUGH
    gy, gx = np.gradient(h, cell)
    slope_deg = np.degrees(np.arctan(np.hypot(gx, gy)))[rough]
    k = int(round(2.0 / cell))
    step_2m = np.abs(h[:, k:] - h[:, :-k])[rough[:, k:] & rough[:, :-k]]
    n = (min(h.shape) // 3) * 3
    blocks = h[:n, :n].reshape(n // 3, 3, n // 3, 3).swapaxes(1, 2).reshape(n // 3, n // 3, 9)
    var = blocks.var(axis=2)
    rough_blocks = rough[1:n:3, 1:n:3]
    clearance = VehicleGeometry().ground_clearance_m
    assert np.percentile(step_2m, 95) < clearance  # 0.35 m
    assert np.median(slope_deg) < 25.0  # ~19° (a 0.08 m std texture of 0.4–2 m wavelengths)
    assert var[rough_blocks].mean() > 0.003  # ≥ 0.3 of the 0.01 m² cost scale: it registers …
    assert var[rough_blocks].mean() > 10 * var[~rough_blocks].mean()  # … and the rest does not (0.0052 vs 0.00027 m²,
    # the rest including the edges of the patches)


def test_cross_turns_left_and_has_a_rough_centre(builtin_scenarios):
    s = builtin_scenarios["cross"]
    start, goal = s.route_xy_m[0], s.route_xy_m[-1]
    assert start[0] < 160 and abs(start[1] - 160) < 1  # enters from the west
    assert abs(goal[0] - 160) < 1 and goal[1] > 250  # leaves to the north
    x = np.arange(150, 170, 0.2)
    centre = _roughness(s, x, np.full_like(x, 160.0))
    x_far = np.arange(40, 60, 0.2)
    approach = _roughness(s, x_far, np.full_like(x_far, 160.0))
    assert centre > 3.0 * approach
    assert s.class_at(160.0, 160.0) == TerrainClass.CROSS
