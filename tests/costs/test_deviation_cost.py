"""J_Γ (eqs. 12–13): Gaussian weights by hand, distance and heading terms, the route lookup vs brute force."""

import numpy as np
import pytest

from planning.costs.cost_config import DeviationCostConfig
from planning.costs.deviation_cost import deviation_cost, gaussian_weights
from planning.costs.equidistant import equidistant_points
from planning.costs.route_lookup import RouteLookup
from tests.costs.conftest import Batch, straight

EXTENT = (-20.0, -42.0, 64.0, 42.0)  # the default map plus 10 m
CFG4 = DeviationCostConfig(points=4)
# N_p = 4: g(1 − n/4) for n = 0 … 4 = g(1), g(.75), g(.5), g(.25), g(0)
G4 = [0.24197072, 0.30113743, 0.35206533, 0.38666812, 0.39894228]  # φ(u) = exp(−u²/2)/√(2π)
MEAN_G4 = sum(G4) / 5  # 1.68078388 / 5 = 0.33615678


def _lookup(route, cell=0.5, window=2):
    return RouteLookup.build(np.asarray(route, float), EXTENT, cell, window)


def test_gaussian_weights_are_the_standard_normal_density():
    np.testing.assert_allclose(gaussian_weights(4), G4, atol=1e-8)


def test_a_candidate_on_the_route_costs_nothing():
    route = _lookup([[-50.0, 0.0], [100.0, 0.0]])
    assert deviation_cost(*_xyt(straight(0.0)), route, CFG4)[0] == pytest.approx(0.0, abs=1e-12)


def test_an_offset_candidate_costs_w_d_times_d_times_the_mean_weight():
    route = _lookup([[-50.0, 0.0], [100.0, 0.0]])
    # 1 m to the left, parallel: d_n = 1, Δθ_n = 0 -> j_n = 0.8 · 1.  J = 0.8 · Σg/(N_p + 1) = 0.8 · 0.33615678
    assert deviation_cost(*_xyt(straight(0.0, start=(0.0, 1.0))), route, CFG4)[0] == pytest.approx(0.8 * MEAN_G4)
    # 2.5 m to the right: 0.8 · 2.5 · 0.33615678 = 0.67231357
    assert deviation_cost(*_xyt(straight(0.0, start=(0.0, -2.5))), route, CFG4)[0] == pytest.approx(2.0 * MEAN_G4)


def test_heading_term_and_driving_against_the_route():
    route = _lookup([[-50.0, 0.0], [100.0, 0.0]])
    b = straight(0.0)
    crabbing = Batch(b.x_m, b.y_m, b.theta_rad + 0.5, b.speed_mps, b.curvature_per_m)  # on the line, heading 0.5 rad
    # j_n = 0.2 · 0.5 = 0.1 -> J = 0.1 · 0.33615678
    assert deviation_cost(*_xyt(crabbing), route, CFG4)[0] == pytest.approx(0.1 * MEAN_G4)
    backwards = _lookup([[100.0, 0.0], [-50.0, 0.0]])  # the same line, travelled towards −x
    # Δθ = π everywhere: J = 0.2 · π · 0.33615678
    assert deviation_cost(*_xyt(b), backwards, CFG4)[0] == pytest.approx(0.2 * np.pi * MEAN_G4)
    # heading 2π + 0.1 is heading 0.1: the difference is wrapped
    wrapped = Batch(b.x_m, b.y_m, b.theta_rad + 2 * np.pi + 0.1, b.speed_mps, b.curvature_per_m)
    assert deviation_cost(*_xyt(wrapped), route, CFG4)[0] == pytest.approx(0.02 * MEAN_G4)


def test_later_points_weigh_more():
    # Diverging from the route: the end (weight g(0)) counts more than the start (g(1)).
    route = _lookup([[-50.0, 0.0], [100.0, 0.0]])
    # points x = 0.5 … 30, y = 0.1 x: equidistant n/4 of the way: y_n = 0.1 (0.5 + 29.5 n/4), θ = atan(0.1)
    x = np.linspace(0.5, 30.0, 60)[None]
    b = Batch(x, 0.1 * x, np.full_like(x, np.arctan(0.1)), np.ones_like(x), 0 * x)
    y_n = 0.1 * (0.5 + 29.5 * np.arange(5) / 4)
    expected = sum(g * (0.8 * y + 0.2 * np.arctan(0.1)) for g, y in zip(G4, y_n)) / 5
    assert deviation_cost(*_xyt(b), route, CFG4)[0] == pytest.approx(expected)


def test_equidistant_points_follow_arc_length_not_time():
    # A decelerating candidate: x = 0, 4, 6, 7, 7.5 (steps 4, 2, 1, 0.5: length 7.5).
    # N_p = 3 -> s = 0, 2.5, 5, 7.5 -> x = 0, 2.5, 5, 7.5
    x = np.array([[0.0, 4.0, 6.0, 7.0, 7.5]])
    ex, ey, eth = equidistant_points(x, 0 * x, 0 * x, 3)
    np.testing.assert_allclose(ex, [[0.0, 2.5, 5.0, 7.5]])
    # standing still: every point at the start
    still = np.full((1, 5), 3.0)
    np.testing.assert_allclose(equidistant_points(still, still, 0 * still, 3)[0], [[3.0] * 4])


def _lookup_vs_brute(vertex_spacing_m, n=4000):
    rng = np.random.default_rng(5)
    a = np.arange(-np.pi / 2, np.pi / 2 + 1e-9, vertex_spacing_m / 30.0)  # half circle, radius 30 m
    route = np.column_stack([30.0 * np.cos(a) - 5.0, 30.0 * np.sin(a)])
    px, py = rng.uniform(-10.0, 54.0, n), rng.uniform(-32.0, 32.0, n)
    d, heading = _lookup(route).query(px, py)
    return (d, heading), _brute(route, px, py)


def test_lookup_matches_brute_force_near_a_curved_route():
    # vertices 1.6 m apart (turning 3.06° each) are resampled to 1 m chords; a chord across a vertex cuts it by
    # at most ½ · ½ · sin 3.06° = 1.3 cm (its ends ½ m either side), so within 5 m of the route |error| ≤ 1.3 cm
    (d, h), (exact_d, exact_h) = _lookup_vs_brute(1.6)
    near = exact_d < 5.0
    np.testing.assert_allclose(d[near], exact_d[near], atol=0.0134)
    np.testing.assert_allclose(np.cos(h[near] - exact_h[near]), 1.0, atol=2e-3)  # 3° per vertex: cos 3° = 0.9986
    assert np.max(np.abs(d - exact_d)) < 0.15  # up to 40 m away: the grid may pick a segment a few metres off
    # a dense track (a vertex every 0.3 m) becomes 1 m chords of the bend: off by ≤ 1²/(8 · 30 m) = 4.2 mm
    # within 3 m of it; 3–5 m away the grid may pick a segment a few metres along: measured ≤ 2 cm
    (d, _), (exact_d, _) = _lookup_vs_brute(0.3)
    np.testing.assert_allclose(d[exact_d < 3.0], exact_d[exact_d < 3.0], atol=4.5e-3)
    np.testing.assert_allclose(d[exact_d < 5.0], exact_d[exact_d < 5.0], atol=0.02)


def test_route_far_off_the_map_uses_brute_force_and_is_exact():
    route = np.array([[-500.0, 300.0], [500.0, 300.0]])  # 300 m to the left, never in the extent
    lookup = _lookup(route)
    assert lookup.fallback
    d, h = lookup.query(np.array([0.0, 20.0]), np.array([0.0, -10.0]))
    np.testing.assert_allclose(d, [300.0, 310.0])
    np.testing.assert_allclose(h, [0.0, 0.0])


def test_bad_routes_are_named():
    from planning.costs import CostInputError
    with pytest.raises(CostInputError, match="M × 2"):
        _lookup([[0.0, 0.0]])
    with pytest.raises(CostInputError, match="non-finite"):
        _lookup([[0.0, 0.0], [np.nan, 1.0]])
    with pytest.raises(CostInputError, match="zero length"):
        _lookup([[1.0, 1.0], [1.0, 1.0]])


def _xyt(b: Batch):
    return b.x_m, b.y_m, b.theta_rad


def _brute(route, px, py):
    a, d = route[:-1], np.diff(route, axis=0)
    ax, ay = px[:, None] - a[:, 0], py[:, None] - a[:, 1]
    t = np.clip((ax * d[:, 0] + ay * d[:, 1]) / (d ** 2).sum(1), 0, 1)
    dist = np.hypot(ax - t * d[:, 0], ay - t * d[:, 1])
    k = dist.argmin(1)
    return dist[np.arange(len(px)), k], np.arctan2(d[k, 1], d[k, 0])
