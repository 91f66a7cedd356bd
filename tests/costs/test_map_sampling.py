"""Bilinear sampling: exact on a plane, cell values at centres, off-map points clamped and flagged."""

import numpy as np
import pytest

from planning.costs.map_sampling import BilinearSampler, sample_layer
from tests.costs.conftest import grid, plane_layers

G = grid(0.0, 4.0, 0.0, 4.0, 1.0)  # 4 × 4 cells of 1 m, centres at 0.5, 1.5, 2.5, 3.5


def test_a_plane_is_reproduced_exactly_between_centres():
    layers = plane_layers(G, a=1.0, bx=0.3, cy=-0.2)
    x, y = np.array([0.5, 1.2, 2.75, 3.5]), np.array([0.5, 3.1, 1.9, 0.8])
    values, outside = sample_layer(layers.elevation_m, G, x, y)
    np.testing.assert_allclose(values, 1.0 + 0.3 * x - 0.2 * y, atol=1e-12)  # bilinear of a plane = the plane
    assert not outside.any()


def test_cell_centres_read_their_cell_and_midpoints_the_mean():
    layer = np.arange(16, dtype=float).reshape(4, 4)  # a[j, i] = 4j + i
    values, _ = sample_layer(layer, G, np.array([2.5, 2.0, 1.5]), np.array([1.5, 1.5, 2.0]))
    # (2.5, 1.5) = centre of (j=1, i=2): 6;  (2.0, 1.5): between i=1 and 2 on row 1: (5 + 6)/2 = 5.5
    # (1.5, 2.0): between rows 1 and 2 at i=1: (5 + 9)/2 = 7
    np.testing.assert_allclose(values, [6.0, 5.5, 7.0])


def test_outer_half_cell_and_off_map_points_read_the_edge_and_only_off_map_are_flagged():
    layer = np.arange(16, dtype=float).reshape(4, 4)
    x = np.array([0.1, 3.9, -5.0, 10.0, 1.5])
    y = np.array([0.5, 3.5, 0.5, 3.5, -0.01])
    s = BilinearSampler(G, x, y)
    # (0.1, 0.5): outer half cell -> a[0,0] = 0;  (3.9, 3.5): a[3,3] = 15;  (−5, 0.5) clamps to a[0,0] = 0;
    # (10, 3.5) clamps to a[3,3] = 15;  (1.5, −0.01): just below the map -> row 0 at i=1: 1
    np.testing.assert_allclose(s.sample(layer), [0.0, 15.0, 0.0, 15.0, 1.0])
    np.testing.assert_array_equal(s.outside, [False, False, True, True, True])
    assert s.outside_count == 3


def test_non_finite_points_are_flagged_and_read_a_finite_value():
    s = BilinearSampler(G, np.array([np.nan, 1.0]), np.array([1.0, np.inf]))
    assert s.outside.all()
    assert np.all(np.isfinite(s.sample(np.ones((4, 4)))))


def test_shapes_are_checked():
    with pytest.raises(ValueError, match="one shape"):
        BilinearSampler(G, np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="grid's"):
        BilinearSampler(G, np.zeros(3), np.zeros(3)).sample(np.zeros((3, 3)))
