"""Properties (hypothesis): order does not matter, bad points are dropped and counted, empty is full."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from perception.cell_statistics import bin_cloud
from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from perception.multires_fill import fill_from_coarser

G = GridGeometry.from_config(GridConfig(x_min_m=-4.0, x_max_m=4.0, y_min_m=-4.0, y_max_m=4.0, cell_m=0.5))

coords = st.floats(-6.0, 6.0, width=32)  # reaches past the ±4 m extent on purpose
clouds = arrays(np.float32, st.tuples(st.integers(0, 300), st.just(3)), elements=coords)
bad_values = st.sampled_from([np.nan, np.inf, -np.inf])


def _fine_stats(points):
    lv = bin_cloud(points, G).levels
    return [np.nan_to_num(a, nan=-1.0) for k in range(3) for a in
            (lv[k].count, lv[k].mean_z_m, lv[k].variance_z_m2, lv[k].max_difference_m)]


@settings(max_examples=60, deadline=None)
@given(clouds, st.randoms(use_true_random=False))
def test_point_order_does_not_matter(points, random):
    order = list(range(len(points)))
    random.shuffle(order)
    for a, b in zip(_fine_stats(points), _fine_stats(points[order])):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)  # float64 sums: only rounding may differ


@settings(max_examples=60, deadline=None)
@given(clouds, st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 2), bad_values), max_size=20))
def test_non_finite_and_outside_points_are_dropped_and_counted(points, corruptions):
    dirty = points.copy()
    for row, col, value in corruptions:
        if len(dirty):
            dirty[row % len(dirty), col] = value
    finite = np.isfinite(dirty).all(axis=1)
    inside = finite & G.contains(np.where(finite, dirty[:, 0], 0), np.where(finite, dirty[:, 1], 0))
    b = bin_cloud(dirty, G)
    assert b.dropped_non_finite == int((~finite).sum())
    assert b.dropped_outside == int((finite & ~inside).sum())
    assert b.points_used == int(inside.sum()) == int(b.levels[0].count.sum())
    clean = bin_cloud(dirty[inside], G)  # the dropped points change nothing else
    np.testing.assert_array_equal(clean.levels[0].count, b.levels[0].count)
    np.testing.assert_allclose(np.nan_to_num(clean.levels[0].mean_z_m), np.nan_to_num(b.levels[0].mean_z_m))


@settings(max_examples=20, deadline=None)
@given(st.floats(-10.0, 10.0))
def test_empty_scan_is_fully_filled_and_flagged_unobserved(prefill):
    f = fill_from_coarser(bin_cloud(np.empty((0, 3), np.float32), G), G, 1, prefill)
    assert np.all(f.observed_level == G.levels)
    assert np.all(f.mean_z_m == prefill) and not np.isnan(f.roughness_m2).any()


@settings(max_examples=40, deadline=None)
@given(clouds)
def test_every_level_holds_the_same_points_and_extremes(points):
    lv = bin_cloud(points, G).levels
    assert lv[0].count.sum() == lv[1].count.sum() == lv[2].count.sum()
    if lv[0].count.sum():  # the coarsest max difference bounds every finer one
        assert np.nanmax(lv[2].max_difference_m) >= np.nanmax(lv[0].max_difference_m)
