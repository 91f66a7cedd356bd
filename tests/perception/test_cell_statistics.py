"""Mean (eq. 1), variance (eq. 2) and max difference (§3.1 c) per cell, at every level, by hand."""

import numpy as np
import pytest

from perception.cell_statistics import bin_cloud
from tests.perception.conftest import cloud


def test_one_cell_mean_variance_and_max_difference(grid4):
    # Three points in fine cell (row 1, col 2): x ∈ [2, 3), y ∈ [1, 2); z = 1, 2, 3.
    b = bin_cloud(cloud((2.1, 1.5, 1.0), (2.5, 1.2, 2.0), (2.9, 1.9, 3.0)), grid4)
    fine = b.levels[0]
    assert fine.count[1, 2] == 3
    assert fine.mean_z_m[1, 2] == pytest.approx(2.0)  # (1 + 2 + 3) / 3
    assert fine.variance_z_m2[1, 2] == pytest.approx(2.0 / 3.0)  # ((−1)² + 0² + 1²) / 3
    assert fine.max_difference_m[1, 2] == pytest.approx(2.0)  # 3 − 1
    assert np.count_nonzero(fine.count) == 1
    assert np.isnan(fine.mean_z_m[0, 0]) and np.isnan(fine.variance_z_m2[0, 0])  # null cells are NaN


def test_coarser_levels_pool_the_points_of_their_blocks(grid4):
    # Fine cells (0, 0) and (1, 1) both lie in medium cell (0, 0) [x, y ∈ [0, 2)].
    b = bin_cloud(cloud((0.5, 0.5, 0.0), (1.5, 1.5, 2.0), (1.6, 1.4, 4.0), (3.5, 3.5, 10.0)), grid4)
    medium, coarse = b.levels[1], b.levels[2]
    assert medium.cell_m == 2.0 and medium.count.shape == (2, 2)
    assert medium.count[0, 0] == 3
    assert medium.mean_z_m[0, 0] == pytest.approx(2.0)  # (0 + 2 + 4) / 3
    assert medium.variance_z_m2[0, 0] == pytest.approx(8.0 / 3.0)  # (4 + 0 + 4) / 3
    assert medium.max_difference_m[0, 0] == pytest.approx(4.0)
    assert medium.count[1, 1] == 1 and medium.variance_z_m2[1, 1] == 0.0  # one point: no spread
    assert coarse.count.shape == (1, 1) and coarse.count[0, 0] == 4
    assert coarse.mean_z_m[0, 0] == pytest.approx(4.0)  # (0 + 2 + 4 + 10) / 4
    assert coarse.max_difference_m[0, 0] == pytest.approx(10.0)


def test_extent_is_half_open_and_drops_are_counted(grid4):
    b = bin_cloud(cloud((0.0, 0.0, 1.0),  # on the lower edge: inside, cell (0, 0)
                        (4.0, 1.0, 1.0),  # on the upper x edge: outside
                        (1.0, -0.01, 1.0),  # just below y_min: outside
                        (np.nan, 1.0, 1.0), (1.0, np.inf, 1.0), (1.0, 1.0, -np.inf)), grid4)
    assert b.levels[0].count[0, 0] == 1
    assert (b.points_in, b.points_used, b.dropped_outside, b.dropped_non_finite) == (6, 1, 2, 3)


def test_wrong_shape_is_rejected_with_the_shape(grid4):
    with pytest.raises(ValueError, match=r"N × 3, got shape \(4, 2\)"):
        bin_cloud(np.zeros((4, 2), np.float32), grid4)
