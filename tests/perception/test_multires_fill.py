"""Null fine cells read from the next coarser level; the coarsest level pre-filled (paper §3.1 a)."""

import numpy as np
import pytest

from perception.cell_statistics import bin_cloud
from perception.multires_fill import fill_from_coarser
from tests.perception.conftest import cloud


def test_fill_reads_the_finest_level_that_saw_the_cell(grid4):
    # Points: z = 1 in fine cell (0, 0), z = 5 in fine cell (3, 3). Fine cells (0, 1), (1, 0), (1, 1)
    # are empty but share medium cell (0, 0) with the first point -> they read its mean, 1. Medium cells
    # (0, 1) and (1, 0) are empty too -> their fine cells read the one coarse cell: (1 + 5) / 2 = 3.
    b = bin_cloud(cloud((0.5, 0.5, 1.0), (3.5, 3.5, 5.0)), grid4)
    f = fill_from_coarser(b, grid4, min_points=1, unobserved_elevation_m=-7.0)
    assert f.observed_level[0, 0] == 0 and f.mean_z_m[0, 0] == 1.0
    assert f.observed_level[0, 1] == 1 and f.mean_z_m[0, 1] == 1.0  # from medium (0, 0)
    assert f.observed_level[3, 3] == 0 and f.mean_z_m[3, 3] == 5.0
    assert f.observed_level[2, 2] == 1 and f.mean_z_m[2, 2] == 5.0  # from medium (1, 1)
    assert f.observed_level[0, 3] == 2 and f.mean_z_m[0, 3] == 3.0  # medium (0, 1) empty -> coarse
    assert f.roughness_m2[0, 3] == 4.0  # ((1−3)² + (5−3)²) / 2
    assert f.max_difference_m[0, 3] == 4.0
    assert not np.isnan(f.mean_z_m).any()
    np.testing.assert_array_equal(np.bincount(f.observed_level.ravel(), minlength=4), [2, 6, 8, 0])


def test_empty_coarsest_cell_holds_the_prefill(grid4):
    f = fill_from_coarser(bin_cloud(np.empty((0, 3), np.float32), grid4), grid4, 1, unobserved_elevation_m=-7.0)
    assert np.all(f.mean_z_m == -7.0) and np.all(f.roughness_m2 == 0.0) and np.all(f.max_difference_m == 0.0)
    assert np.all(f.observed_level == 3)  # 3 levels: 3 means "pre-filled"


def test_min_points_makes_sparse_cells_null(grid4):
    b = bin_cloud(cloud((0.5, 0.5, 1.0), (1.5, 0.5, 2.0), (1.6, 0.6, 4.0)), grid4)
    f = fill_from_coarser(b, grid4, min_points=2, unobserved_elevation_m=0.0)
    assert f.observed_level[0, 1] == 0 and f.mean_z_m[0, 1] == 3.0  # two points: (2 + 4) / 2
    assert f.observed_level[0, 0] == 1  # one point only -> medium cell (0, 0): 3 points
    np.testing.assert_allclose(f.mean_z_m[0, 0], 7.0 / 3.0)  # (1 + 2 + 4) / 3


def test_a_cell_with_too_few_points_for_a_variance_reads_it_from_a_coarser_level(grid4):
    # Fine cell (0, 0) holds one point (z = 1): its mean is its own, but one point's variance (0) says nothing of
    # its roughness. With min_points_variance = 2 the variance comes from medium cell (0, 0), which holds the
    # three points z = 1, 2, 4: mean 7/3, variance (1 + 4 + 16)/3 − (7/3)² = 7 − 49/9 = 14/9.
    b = bin_cloud(cloud((0.5, 0.5, 1.0), (1.5, 0.5, 2.0), (1.6, 0.6, 4.0)), grid4)
    paper = fill_from_coarser(b, grid4, min_points=1, unobserved_elevation_m=0.0)
    assert paper.roughness_m2[0, 0] == 0.0 == b.levels[0].variance_z_m2[0, 0]  # one point: its own 0, smooth
    f = fill_from_coarser(b, grid4, min_points=1, unobserved_elevation_m=0.0, min_points_variance=2)
    assert f.mean_z_m[0, 0] == 1.0 and f.observed_level[0, 0] == 0  # the mean stays the cell's own
    assert f.roughness_m2[0, 0] == b.levels[1].variance_z_m2[0, 0]  # the medium cell's, to the bit
    np.testing.assert_allclose(f.roughness_m2[0, 0], 14.0 / 9.0)
    # fine cell (0, 1) has two points (z = 2, 4): enough, its own variance (4 + 16)/2 − 3² = 1
    assert f.roughness_m2[0, 1] == b.levels[0].variance_z_m2[0, 1] == 1.0
    np.testing.assert_array_equal(f.mean_z_m, paper.mean_z_m)  # only the variance moves
    np.testing.assert_array_equal(f.max_difference_m, paper.max_difference_m)


def test_variance_threshold_below_the_mean_threshold_is_refused(grid4):
    b = bin_cloud(cloud((0.5, 0.5, 1.0)), grid4)
    with pytest.raises(ValueError, match=r"min_points_variance \(1\) must be at least min_points \(2\)"):
        fill_from_coarser(b, grid4, min_points=2, unobserved_elevation_m=0.0, min_points_variance=1)
