"""The peer a user would reach for, scipy.stats.binned_statistic_2d, gives the same statistics."""

import numpy as np
import pytest
from scipy.stats import binned_statistic_2d

from perception.cell_statistics import bin_cloud
from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_mean_variance_and_max_difference_match_scipy_at_every_level(seed):
    g = GridGeometry.from_config(GridConfig())
    rng = np.random.default_rng(seed)
    n = 50_000
    # A scan-like cloud: dense near the ego, sparse far away, some points off the map; z a few metres.
    r = rng.exponential(15.0, n)
    a = rng.uniform(-np.pi, np.pi, n)
    pts = np.column_stack([r * np.cos(a), r * np.sin(a), rng.normal(0.0, 0.5, n) + 0.02 * r]).astype(np.float32)
    inside = g.contains(pts[:, 0], pts[:, 1])  # scipy keeps points on the last upper edge; we use [min, max)
    x, y, z = (pts[inside, k].astype(np.float64) for k in range(3))
    binned = bin_cloud(pts, g)
    for level, stats in enumerate(binned.levels):
        ex, ey = g.edges(level)

        def peer(statistic):  # scipy's result is [x bin, y bin]; ours is [row = y, col = x]
            return binned_statistic_2d(x, y, z, statistic=statistic, bins=[ex, ey]).statistic.T

        count = peer("count")
        np.testing.assert_array_equal(stats.count, count)
        seen = count > 0
        np.testing.assert_allclose(stats.mean_z_m[seen], peer("mean")[seen], atol=1e-5)
        np.testing.assert_allclose(stats.variance_z_m2[seen], peer("std")[seen] ** 2, atol=1e-5)
        np.testing.assert_allclose(stats.max_difference_m[seen], (peer("max") - peer("min"))[seen], atol=1e-5)
        assert np.isnan(stats.mean_z_m[~seen]).all()
