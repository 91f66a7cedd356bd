"""M_o threshold, the attractive / repulsive potentials of eqs. 4–5 at known distances, M_f on a grid."""

import numpy as np
import pytest

from perception.map_config import ObstacleConfig, PotentialFieldConfig
from perception.multires_fill import FilledStatistics
from perception.obstacle_map import obstacle_map
from perception.potential_field import attractive_potential, obstacle_distance, potential_field, repulsive_potential

PF = PotentialFieldConfig()  # θ = 0.2, η = 50, d* = 10 m, D* = 2 m


def _filled(diff, level):
    diff = np.asarray(diff, float)
    z = np.zeros_like(diff)
    return FilledStatistics(z, z, diff, np.asarray(level, np.int8))


def test_obstacle_where_max_difference_exceeds_the_threshold():
    f = _filled([[0.29, 0.31, 0.30]], [[0, 0, 0]])  # threshold 0.3 m, strictly greater
    np.testing.assert_array_equal(obstacle_map(f, (1, 2, 4), ObstacleConfig()), [[0, 1, 0]])


def test_threshold_scales_with_the_level_a_value_came_from():
    # ε = 0.9 m read from level 2 (4 × coarser): threshold 4 · 0.3 = 1.2 m -> no obstacle; 1.3 m -> obstacle.
    # Pre-filled cells (level 3 of 3) carry ε = 0 and are never obstacles.
    f = _filled([[0.9, 1.3, 0.5, 0.0]], [[2, 2, 1, 3]])  # level 1: 2 · 0.3 = 0.6 > 0.5 -> free
    np.testing.assert_array_equal(obstacle_map(f, (1, 2, 4), ObstacleConfig()), [[0, 1, 0, 0]])
    unscaled = ObstacleConfig(scale_with_cell_size=False)
    np.testing.assert_array_equal(obstacle_map(f, (1, 2, 4), unscaled), [[1, 1, 1, 0]])


def test_attractive_potential_quadratic_then_conic():
    u = attractive_potential(np.array([0.0, 5.0, 10.0, 20.0]), PF)
    # ½·0.2·5² = 2.5; at d* both branches give ½·0.2·100 = 10; beyond: 0.2·10·20 − ½·0.2·10² = 40 − 10 = 30
    np.testing.assert_allclose(u, [0.0, 2.5, 10.0, 30.0])
    eps = 1e-6  # continuous in value and slope at d*: slope θ·d* = 2 on both sides
    assert (attractive_potential(10 + eps, PF) - attractive_potential(10 - eps, PF)) / (2 * eps) == pytest.approx(2.0)


def test_repulsive_potential_inside_and_beyond_its_range():
    u = repulsive_potential(np.array([0.25, 1.0, 2.0, 2.5]), PF)
    # ½·50·(1/0.25 − 1/2)² = 25·3.5² = 306.25; ½·50·(1 − 0.5)² = 6.25; at D* exactly 0; beyond D*: 0
    np.testing.assert_allclose(u, [306.25, 6.25, 0.0, 0.0])


def test_distance_transform_and_field_on_a_grid():
    obstacles = np.zeros((5, 9), np.uint8)
    obstacles[2, 4] = 1  # one obstacle in the middle, cells of 0.5 m
    d = obstacle_distance(obstacles, 0.5)
    assert d[2, 4] == 0.0 and d[2, 6] == 1.0 and d[2, 8] == 2.0  # 2 and 4 cells along x
    assert d[0, 6] == pytest.approx(np.hypot(1.0, 1.0))  # 2 cells in x and y
    x, y = np.meshgrid(np.arange(9) * 0.5, np.arange(5) * 0.5)
    goal = np.array([4.0, 1.0])  # the centre of cell (2, 8)
    m_f = potential_field((x, y), goal, obstacles, 0.5, PF)
    assert m_f[2, 8] == pytest.approx(0.0)  # at the goal, 2 m from the obstacle: U_att = 0, U_rep = 0
    assert m_f[2, 6] == pytest.approx(0.5 * 0.2 * 1.0 ** 2 + 6.25)  # 1 m from both
    assert m_f[2, 4] == pytest.approx(0.5 * 0.2 * 2.0 ** 2 + 306.25)  # obstacle cell: D floored at cell/2


def test_no_obstacle_means_no_repulsion():
    assert np.all(np.isinf(obstacle_distance(np.zeros((3, 3), np.uint8), 0.5)))
    x, y = np.meshgrid(np.arange(3.0), np.arange(3.0))
    m_f = potential_field((x, y), np.array([0.0, 0.0]), np.zeros((3, 3), np.uint8), 1.0, PF)
    np.testing.assert_allclose(m_f, 0.1 * (x ** 2 + y ** 2))  # ½θd², all within d*
