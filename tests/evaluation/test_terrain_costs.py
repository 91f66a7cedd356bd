"""The learner's J_h and J_r felt on the true terrain (an evaluation instrument): the planner's frame of each
candidate turned into the world, the human's own feel of the surface, the geometric costs kept."""

from types import SimpleNamespace

import numpy as np
import pytest

from lab.evaluation.terrain_costs import TerrainCosts
from sim_bridge.terrain.heightmap import Heightmap


def _plane(slope_x: float, slope_y: float) -> Heightmap:
    """z = slope_x · x + slope_y · y on 0.2 m cells over [0, 40) m²."""
    y, x = np.mgrid[0:200, 0:200] * 0.2
    return Heightmap((slope_x * x + slope_y * y).astype(np.float32), 0.2)


ANGLES = np.array([0.0, 0.1, -0.2])  # rad from the start frame's x


def _straight(m: int = 3) -> np.ndarray:
    """m candidates from the start, 10 m straight at ANGLES, 20 steps of 0.5 m, t = 0 first: (m, 21, 2)."""
    s = np.arange(21) * 0.5
    return np.stack([np.column_stack([s * np.cos(a), s * np.sin(a)]) for a in ANGLES[:m]])


def test_height_and_roughness_come_from_the_terrain_along_the_turned_path():
    planner = np.array([[9.0, 9.0, 0.25, 0.5], [8.0, 8.0, 0.75, 1.5], [7.0, 7.0, 1.25, 2.5]])
    # Start at (20, 5) facing +y (yaw 90°): the candidates run up the world's y, at their angle a from it. On
    # z = 0.1 y the human feels a slope of 0.1 cos a → J_h = 0.1 cos a / 0.3 (the planner's height scale); its
    # 0.4 m window (2 × 2 samples 0.2 m apart) holds z and z + 0.02 along y: variance 0.01² = 1e-4 m² →
    # J_r = 1e-4 / 0.01 = 0.01, whatever the path's direction.
    facing_y = SimpleNamespace(start_pose=(20.0, 5.0, np.pi / 2))
    out = TerrainCosts(_plane(0.0, 0.1))(facing_y, _straight(), planner)
    np.testing.assert_allclose(out[:, 0], 0.1 * np.cos(ANGLES) / 0.3, rtol=2e-3)  # float32 heights
    np.testing.assert_allclose(out[:, 1], 0.01, rtol=1e-3)
    np.testing.assert_array_equal(out[:, 2:], planner[:, 2:])  # deviation and smoothness: the planner's geometry
    # the same paths on z = 0.1 x run across the slope: a height change of 0.1 |sin a| along them, the same window
    # variance (the slope lies across the window now)
    across = TerrainCosts(_plane(0.1, 0.0))(facing_y, _straight(), planner)
    np.testing.assert_allclose(across[:, 0], 0.1 * np.abs(np.sin(ANGLES)) / 0.3, atol=2e-4)
    np.testing.assert_allclose(across[:, 1], 0.01, rtol=1e-3)
    assert planner[0, 0] == 9.0  # the planner's array is not written


def test_flat_ground_costs_nothing_to_height_and_roughness():
    out = TerrainCosts(_plane(0.0, 0.0))(SimpleNamespace(start_pose=(5.0, 5.0, 0.3)), _straight(2),
                                         np.ones((2, 4)))
    np.testing.assert_array_equal(out, [[0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 1.0]])


def test_a_collection_run_without_a_terrain_seed_is_refused(tmp_path):
    from lab.evaluation.terrain_costs import terrain_costs_of

    (tmp_path / "collection.json").write_text('{"runs": [], "command": ""}')
    with pytest.raises(ValueError, match="run run000_base names no terrain seed"):
        terrain_costs_of(tmp_path, {"name": "run000_base", "scenario": "base", "files": []})
