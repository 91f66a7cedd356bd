"""The simulated human's paths, terrain feel and Boltzmann choice, with values worked out by hand."""

from types import SimpleNamespace

import numpy as np
import pytest

from sim_bridge.human.boltzmann import boltzmann_choice, choice_probabilities
from sim_bridge.human.human_config import HumanConfig
from sim_bridge.human.lane_paths import RouteFrame, lane_paths
from sim_bridge.human.terrain_feel import SCALES, TerrainFeel
from sim_bridge.terrain.scenario import TerrainClass

STRAIGHT = RouteFrame.of(np.array([[0.0, 0.0], [200.0, 0.0]]))


def test_lane_paths_start_at_the_vehicle_and_settle_on_their_lane():
    p = lane_paths(STRAIGHT, 10.0, 1.0, 0.0, 4.0, [-4.0, 0.0, 4.0], [12.0])
    assert p.xy.shape == (3, 60, 2)  # 3 lanes × 1 blend, 6 s at 0.1 s
    # 4 m/s × 0.1 s = 0.4 m along; the quintic barely moves in the first 0.4 / 12 of its blend
    np.testing.assert_allclose(p.xy[:, 0, 0], 10.4, atol=1e-9)
    np.testing.assert_allclose(p.offset_m[:, 0], 1.0, atol=0.01)
    # past the 12 m blend (s = 10 + 12: after 3 s) each holds its lane exactly; 6 s → s = 34 m
    np.testing.assert_allclose(p.offset_m[:, 30:], np.repeat([[-4.0], [0.0], [4.0]], 30, axis=1), atol=1e-12)
    np.testing.assert_allclose(p.xy[:, -1], [[34.0, -4.0], [34.0, 0.0], [34.0, 4.0]], atol=1e-9)
    # heading 0.2 rad to the left of the route: the lane-0 path first keeps climbing (dd/ds = tan 0.2)
    q = lane_paths(STRAIGHT, 10.0, 0.0, 0.2, 4.0, [0.0], [12.0])
    assert (q.offset_m[0, 1] - q.offset_m[0, 0]) / 0.4 == pytest.approx(np.tan(0.2), rel=0.1)


def _plane(slope_x=0.0, bumps=False):
    x = np.arange(0, 100, 0.2)
    xx, yy = np.meshgrid(x, np.arange(-20, 20, 0.2))
    h = slope_x * xx + (0.05 * ((np.round(xx / 0.2) + np.round(yy / 0.2)) % 2 * 2 - 1) if bumps else 0.0)

    def height_at(px, py):
        i = np.clip(np.rint(np.asarray(px) / 0.2).astype(int), 0, len(x) - 1)
        j = np.clip(np.rint((np.asarray(py) + 20) / 0.2).astype(int), 0, 199)
        return h[j, i]
    return SimpleNamespace(heights_m=h, cell_m=0.2, origin_x_m=0.0, origin_y_m=-20.0, shape=h.shape,
                           height_at=height_at)


def test_terrain_feel_on_a_plane_and_on_a_checkerboard():
    p = lane_paths(STRAIGHT, 10.0, 0.0, 0.0, 4.0, [0.0], [12.0])
    heading = np.zeros(p.offset_m.shape)
    # a 10 % grade along the route: |Δz/Δs| = 0.1 everywhere → J_h = 0.1 / 0.3; on the route, straight.
    # The window (0.5 m / 0.2 m → 2 samples) of a plane holds z and z + 0.02: variance 0.01² = 1e-4 m²
    # (the maps' M_r counts a slope within a cell the same way) → J_r = 1e-4 / 0.01 = 0.01
    j = TerrainFeel(_plane(slope_x=0.1)).costs(p.xy, p.offset_m, heading, np.array([10.0, 0.0]))
    np.testing.assert_allclose(j[0], [0.1 / 0.3, 0.01, 0.0, 0.0], atol=1e-6)
    # ±5 cm checkerboard: in a window of an odd number of cells the variance ≈ 0.05² = 0.0025 m²
    # (k = 0.5/0.2 → 2 cells: exactly 0.0025) → J_r ≈ 0.25
    feel = TerrainFeel(_plane(bumps=True))
    j = feel.costs(p.xy, p.offset_m, heading, np.array([10.0, 0.0]))
    assert j[0, 1] == pytest.approx(0.0025 / SCALES[1], rel=0.05)


def test_deviation_and_smoothness_grow_with_the_lane_change():
    p = lane_paths(STRAIGHT, 10.0, 0.0, 0.0, 4.0, [0.0, 2.0, 8.0], [12.0])
    j = TerrainFeel(_plane()).costs(p.xy, p.offset_m, np.zeros(p.offset_m.shape), np.array([10.0, 0.0]))
    assert j[0, 2] == pytest.approx(0.0, abs=1e-9) and j[0, 3] == pytest.approx(0.0, abs=1e-9)
    assert 0 < j[1, 2] < j[2, 2] and 0 < j[1, 3] < j[2, 3]
    # holding 8 m off for the last half: deviation ≥ 0.8 · 8 · (mean g over the second half ≈ 0.37) / 2 / 0.4
    assert j[2, 2] > 0.8 * 8 * 0.37 / 2 / 0.4


def test_boltzmann_probabilities_and_sampling():
    p = choice_probabilities(np.array([0.0, 0.1, np.inf]), 0.05)
    # e^0 : e^−2 : 0 → 0.8808, 0.1192, 0
    np.testing.assert_allclose(p, [1 / (1 + np.exp(-2)), np.exp(-2) / (1 + np.exp(-2)), 0.0], rtol=1e-12)
    rng = np.random.default_rng(7)
    picks = np.bincount([boltzmann_choice(np.array([0.0, 0.1, np.inf]), 0.05, rng)[0] for _ in range(4000)],
                        minlength=3)
    assert picks[2] == 0 and abs(picks[1] / 4000 - 0.1192) < 0.02  # binomial σ = 0.005
    assert boltzmann_choice(np.array([0.3, 0.0, 0.2]), 1e-6, rng) == (1, 1.0)  # T → 0: the least cost, surely
    with pytest.raises(ValueError, match="finite"):
        choice_probabilities(np.array([np.inf, np.nan]), 0.1)
    with pytest.raises(ValueError, match="temperature"):
        choice_probabilities(np.array([0.0]), 0.0)


def test_hidden_weights_per_terrain_class_default_to_the_papers_table():
    cfg = HumanConfig()
    assert cfg.weights_for(TerrainClass.RAMP) == pytest.approx((0.879, 0.085, 0.007, 0.028), rel=1e-2)
    assert sum(cfg.weights_for(TerrainClass.ROUGH)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="missing"):
        HumanConfig(weights={"base": (1.0, 0.0, 0.0, 0.0)})
    with pytest.raises(ValueError, match="positive sum"):
        HumanConfig(weights={**HumanConfig().weights, "ramp": (0.0, 0.0, 0.0, 0.0)})
