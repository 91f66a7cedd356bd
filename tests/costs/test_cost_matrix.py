"""The (m, 4) matrix: column order, normalisation, rejected rows, f = w·J, a real MapStack, bad input."""

import numpy as np
import pytest

from perception.ego_state import EgoState
from perception.map_builder import MapBuilder, MapInputs
from planning.costs import CostConfig, CostInputError, CostLayers, NormalisationConfig, evaluate_costs, total_cost
from planning.costs.cost_matrix import cost_matrix
from tests.costs.conftest import Batch, arc, grid, plane_layers, stack, straight

G = grid()
ROUTE = np.array([[-50.0, 0.0], [100.0, 0.0]])
RAW = CostConfig(normalisation=NormalisationConfig(mode="none"))


def test_columns_are_height_roughness_deviation_smoothness():
    layers = plane_layers(G, bx=0.1, roughness=0.004)
    r = evaluate_costs(stack(straight(0.0, start=(0.0, 1.0)), arc(0.1)), layers, ROUTE, RAW)
    # straight, 1 m left of the route: J_h = 0.1 (up the slope), J_r = 0.004, J_Γ = 0.8 · 1 · mean g (N_p = 12:
    # 0.33960867), J_s = 0
    np.testing.assert_allclose(r.raw[0], [0.1, 0.004, 0.8 * 0.33960867, 0.0], rtol=1e-6, atol=1e-12)
    # the arc: J_s = 0.01 · 59 · 20 sin(0.025) = 0.29496927 (tests/costs/test_roughness_and_smoothness.py)
    assert r.raw[1, 3] == pytest.approx(0.29496927, rel=1e-7)
    assert r.valid.all() and r.rejected == 0 and not r.route_fallback


def test_scale_normalisation_divides_by_the_physical_scales():
    layers = plane_layers(G, bx=0.1, roughness=0.004)
    b = stack(straight(0.0, start=(0.0, 1.0)), arc(0.1))
    r = evaluate_costs(b, layers, ROUTE)  # default: mode "scale", scales (0.3, 0.01 m², 0.4, 0.1 /m)
    np.testing.assert_allclose(r.costs, r.raw / [0.3, 0.01, 0.4, 0.1])
    assert r.costs[0, 0] == pytest.approx(0.1 / 0.3)  # a 10 % grade is a third of a unit


def test_minmax_spans_zero_to_one_and_does_not_stretch_noise():
    layers = plane_layers(G, bx=0.1, roughness=0.004)
    b = stack(straight(0.0, start=(0.0, 1.0)), straight(0.0, start=(0.0, 3.0)), arc(0.1))
    cfg = CostConfig(normalisation=NormalisationConfig(mode="minmax"))
    r = evaluate_costs(b, layers, ROUTE, cfg)
    assert r.costs[:, 2].min() == 0.0 and r.costs[:, 2].max() == pytest.approx(1.0)  # J_Γ varies: [0, 1]
    # J_r is 0.004 for all three: spread 0 < floor 0.05 · 0.01 m² -> every candidate (0.004 − 0.004)/floor = 0
    np.testing.assert_allclose(r.costs[:, 1], 0.0, atol=1e-9)


def test_a_non_finite_candidate_is_rejected_and_the_others_are_unchanged():
    layers = plane_layers(G, bx=0.1, roughness=0.004)
    good = stack(straight(0.0), arc(0.05))
    alone = evaluate_costs(good, layers, ROUTE)
    bad = straight(0.3)
    bad.x_m[0, 17] = np.nan
    mixed = evaluate_costs(stack(good, bad), layers, ROUTE)
    np.testing.assert_array_equal(mixed.valid, [True, True, False])
    assert mixed.rejected == 1
    np.testing.assert_allclose(mixed.costs[:2], alone.costs)
    assert np.all(np.isinf(mixed.costs[2])) and np.all(np.isnan(mixed.raw[2]))
    f = total_cost(mixed.costs, (0.184, 0.377, 0.167, 0.272))
    assert np.isinf(f[2]) and np.all(np.isfinite(f[:2]))


def test_points_off_the_map_are_counted_per_candidate():
    layers = plane_layers(G)
    # 8 m/s straight ahead: points x = 0.8 … 48 m, inside (x < 54); backwards from x = 0: x = −0.8 … −48, of which
    # x < −10 (the map's back edge) is off: −0.8 k < −10 for k ≥ 13 -> 48 of 60 points
    r = evaluate_costs(stack(straight(0.0, speed_mps=8.0), straight(np.pi, speed_mps=8.0)), layers, ROUTE)
    np.testing.assert_array_equal(r.outside_points, [0, 48])


def test_total_cost_normalises_the_weights():
    c = np.array([[1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 0.0, 10.0]])
    # w = (2, 0, 0, 2) -> w/Σw = (0.5, 0, 0, 0.5): f = 0.5 · 1 + 0.5 · 4 = 2.5 and 0.5 · 10 = 5
    np.testing.assert_allclose(total_cost(c, (2.0, 0.0, 0.0, 2.0)), [2.5, 5.0])
    np.testing.assert_allclose(total_cost(c, (20.0, 0.0, 0.0, 20.0)), [2.5, 5.0])  # the scale of w is gone
    for bad in ((0.0, 0.0, 0.0, 0.0), (1.0, -1.0, 0.0, 1.0), (1.0, np.nan, 0.0, 1.0), (1.0, 1.0)):
        with pytest.raises(CostInputError, match="weights"):
            total_cost(c, bad)


def test_a_real_map_stack_of_a_ramp():
    # A LiDAR-free check of the whole path: a cloud of a 20 % ramp z = 0.2 x seen from the origin, through the
    # map builder (cell means at 0.5 m), then J_h of a straight candidate up the ramp = 0.2.
    x, y = np.meshgrid(np.arange(-9.9, 53.9, 0.25), np.arange(-31.9, 31.9, 0.25))
    cloud = np.column_stack([x.ravel(), y.ravel(), 0.2 * x.ravel()]).astype(np.float32)
    ego = EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.array([5.0, 0.0]))
    maps = MapBuilder().step(MapInputs(cloud, ego, ROUTE), 0)
    r = evaluate_costs(straight(0.0), maps, ROUTE, RAW)
    assert r.raw[0, 0] == pytest.approx(0.2, abs=1e-4)  # float32 points: cell means to ~1e-5 m
    # every 0.5 m cell holds points at two x, 0.25 m apart: z differs by 0.2 · 0.25 = 0.05 m, equally many of each ->
    # variance (0.05/2)² = 6.25e-4 m² in every cell, so J_r = 6.25e-4
    assert r.raw[0, 1] == pytest.approx(6.25e-4, rel=1e-3)


def test_bad_inputs_are_named():
    layers = plane_layers(G)
    b = straight(0.0)
    with pytest.raises(CostInputError, match="curvature_per_m"):
        cost_matrix(Batch(b.x_m, b.y_m, b.theta_rad, b.speed_mps, b.curvature_per_m[:, :10]), layers, ROUTE)
    with pytest.raises(CostInputError, match="no 'x_m'"):
        cost_matrix(object(), layers, ROUTE)
    nan_map = CostLayers(G, np.where(G.centres_xy[0] > 5, np.nan, 0.0), layers.roughness_m2)
    with pytest.raises(CostInputError, match="elevation_m holds"):
        cost_matrix(b, nan_map, ROUTE)
    with pytest.raises(CostInputError, match="route"):
        cost_matrix(b, layers, np.zeros((1, 2)))
