"""Prepared candidates and the world-frame route lookup give the costs of the per-call path."""

import numpy as np
import pytest

from perception.cloud_transform import route_to_map
from perception.ego_state import EgoState
from planning.costs import CostConfig, CostInputError, CostLayers, NormalisationConfig, evaluate_costs
from planning.costs.prepared_candidates import PreparedCandidates
from planning.costs.route_lookup import RouteLookup
from planning.costs.route_window import RouteWindowLookup
from tests.costs.conftest import Batch, arc, grid, plane_layers, stack, straight

G = grid()
RAW = CostConfig(normalisation=NormalisationConfig(mode="none"))
BEND = np.column_stack([np.linspace(-50, 150, 201), 8.0 * np.sin(np.linspace(-50, 150, 201) / 30.0)])


def _batch() -> Batch:
    return stack(straight(0.0, start=(0.0, 1.0)), arc(0.1), arc(-0.04), straight(0.3, speed_mps=2.0))


def test_prepared_candidates_cost_what_raw_candidates_cost():
    layers = plane_layers(G, a=0.5, bx=0.1, cy=-0.05, roughness=0.004)
    b = _batch()
    raw = evaluate_costs(b, layers, BEND, RAW)
    prepared = evaluate_costs(PreparedCandidates.build(b, G, RAW), layers, BEND, RAW)
    np.testing.assert_array_equal(prepared.raw, raw.raw)  # one code path: bit-equal
    # A subset in another order costs its rows of the whole set: rows (3, 1) → raw rows 3 and 1.
    sub = evaluate_costs(PreparedCandidates.build(b, G, RAW).take([3, 1]), layers, BEND, RAW)
    np.testing.assert_array_equal(sub.raw, raw.raw[[3, 1]])
    # The straight up a 0.1 slope along x and −0.05 along y at heading 0: J_h = 0.1 (eq. 9 on a plane)
    assert raw.raw[0, 0] == pytest.approx(0.1, rel=1e-9)


def test_prepared_candidates_keep_rejected_rows_in_place():
    b = _batch()
    b.x_m[1, 7] = np.nan
    pc = PreparedCandidates.build(b, G, RAW)
    r = evaluate_costs(pc, plane_layers(G), BEND, RAW)
    assert list(r.valid) == [True, False, True, True] and np.isinf(r.costs[1]).all() and np.isnan(r.raw[1]).all()
    assert pc.at_point("x_m", 7)[1] == 0.0  # computed on zeros, never on the NaN
    np.testing.assert_allclose(r.raw[[0, 2, 3]], evaluate_costs(stack(straight(0.0, start=(0.0, 1.0)), arc(
        -0.04), straight(0.3, speed_mps=2.0)), plane_layers(G), BEND, RAW).raw,
                               rtol=1e-12)  # the valid rows as if alone (one matrix product: last-bit rounding)


def test_prepared_for_another_grid_or_n_p_is_refused_by_name():
    pc = PreparedCandidates.build(_batch(), grid(cell=1.0), RAW)
    with pytest.raises(CostInputError, match="prepared for grid"):
        evaluate_costs(pc, plane_layers(G), BEND, RAW)
    pc = PreparedCandidates.build(_batch(), G, CostConfig(deviation={"points": 6}))
    with pytest.raises(CostInputError, match="N_p = 6"):
        evaluate_costs(pc, plane_layers(G), BEND, RAW)


def test_world_window_lookup_equals_the_map_frame_lookup():
    window = RouteWindowLookup(BEND, G)
    rng = np.random.default_rng(3)
    px, py = rng.uniform(-10, 54, 2000), rng.uniform(-15, 15, 2000)
    for ego in ((0.0, 0.0, 0.0), (12.0, 3.0, 0.4), (60.0, -4.0, -0.3)):
        in_map = route_to_map(BEND, EgoState(np.array([ego[0], ego[1], 0.0]), 0.0, 0.0, ego[2], np.zeros(2)))
        ref = RouteLookup.build(in_map, (-20.0, -42.0, 64.0, 42.0), 0.5, 2, 1.0)
        d_ref, h_ref = ref.query(px, py)
        d, h = window.in_map_frame(*ego).query(px, py)
        # both exact distances to the nearest resampled segment: equal up to the resampling (route points
        # every 1 m on a bend of radius ≥ 30²/8 = 112 m: a chord is ≤ 1²/(8·112) = 1.1 mm inside the arc)
        # within 3 m of the route: exact on both (route_lookup.py); farther, each grid's quantisation may
        # pick a neighbouring segment: ≤ 15 cm (the bound route_lookup.py measures)
        near = d_ref < 3.0
        assert near.sum() > 100
        np.testing.assert_allclose(d[near], d_ref[near], atol=2e-3)
        np.testing.assert_allclose(d, d_ref, atol=0.15)
        dh = np.angle(np.exp(1j * (h - h_ref)))[near]
        assert np.max(np.abs(dh)) < 0.05  # heading in the map frame: world heading − ego yaw (1 m segments)
    # (0,0) → (12,3): within 25 m of the centre, no rebuild; (60, −4) is 60 m away: one rebuild
    assert window.builds == 2


def test_world_window_covers_the_whole_map_until_it_recentres():
    window = RouteWindowLookup(BEND, G)
    # map corners are ≤ hypot(54, 32) = 62.8 m from the ego, + 10 m margin + 25 m recentring = 97.8 m
    assert window.half_size_m == pytest.approx(np.hypot(54.0, 32.0) + 10.0 + 25.0)
    with pytest.raises(ValueError, match="finite"):
        window.in_map_frame(np.nan, 0.0, 0.0)


def test_cross_slope_under_the_tracks_is_the_planes_slope_for_any_gauge():
    # M_h = 0.3·y: a straight candidate along x has its left track 0.3·gauge higher → tan(roll) = 0.3
    layers = plane_layers(G, cy=0.3)
    for gauge in (1.0, 2.0, 3.0):
        pc = PreparedCandidates.build(straight(0.0, start=(0.0, 1.0)), G, RAW, track_gauge_m=gauge)
        assert pc.cross_slopes(layers.elevation_m)[0].max() == pytest.approx(0.3, rel=1e-9)
        assert pc.take([0]).cross_slopes(layers.elevation_m)[0].max() == pytest.approx(0.3, rel=1e-9)
    with pytest.raises(CostInputError, match="track_gauge_m"):
        PreparedCandidates.build(straight(0.0), G, RAW, track_gauge_m=0.0)


def test_cross_slope_on_an_embankment_crest_is_the_flanks_slope():
    # Flat for y ≥ 0.25 m, falling 0.5 m per metre below (a crest along x). A candidate along y = 0.25 with a
    # 2 m gauge: left track (y = 1.25) and centre at 0, right track (y = −0.75) at −0.5. The tracks differ by
    # 0.5 over 2 m (0.25, 14°), but the vehicle tips about the crest at the flank's slope: 0.5 / 1 m = 0.5 (26.6°).
    x, y = G.centres_xy
    layers = CostLayers(G, 0.5 * np.minimum(y - 0.25, 0.0), np.zeros(G.shape))
    pc = PreparedCandidates.build(straight(0.0, start=(0.0, 0.25)), G, RAW, track_gauge_m=2.0)
    assert pc.cross_slopes(layers.elevation_m)[0].max() == pytest.approx(0.5, rel=1e-9)
