"""Null cells of the finest grid read from the next coarser grid (paper §3.1 a).

"If the grid map with the highest resolution has a null cell, the value is read from the lower
resolution map. The lowest resolution grid map is initialized with blank values to ensure that
there are no null values." Reading level by level from coarse to fine is the same as taking, for
each fine cell, the finest level at which the cell (or the block holding it) has points; the
coarsest level's nulls hold the pre-fill. ``observed_level`` records which level each value came
from: 0 … L−1, or L where no level saw the cell (the pre-fill).

The roughness (M_r, eq. 2's variance) may ask for more points than the mean: one point has a variance of
0 — it reads as perfectly smooth ground although it says nothing of the cell's roughness — and two are a
noisy estimate. A cell with fewer than ``min_points_variance`` points is null for the roughness alone and
reads it from the finest coarser level that has enough (the same rule, applied to the statistic that
needs the points); where no level has, it is the pre-fill's 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.cell_statistics import BinnedCloud
from perception.grid_geometry import GridGeometry


@dataclass(frozen=True)
class FilledStatistics:
    """Fine-resolution (ny, nx) arrays, no NaN anywhere."""

    mean_z_m: np.ndarray
    roughness_m2: np.ndarray  # M_r: the variance of z (eq. 2)
    max_difference_m: np.ndarray
    observed_level: np.ndarray  # int8: level the value came from; == levels where pre-filled


def fill_from_coarser(binned: BinnedCloud, geometry: GridGeometry, min_points: int,
                      unobserved_elevation_m: float, min_points_variance: int | None = None) -> FilledStatistics:
    """``min_points``: the points a cell needs to hold a value; ``min_points_variance`` (None: the same):
    the points it needs to hold a roughness."""
    min_var = min_points if min_points_variance is None else int(min_points_variance)
    if min_var < min_points:
        raise ValueError(f"min_points_variance ({min_var}) must be at least min_points ({min_points}): a cell "
                         f"without a mean has no variance")
    L = geometry.levels
    shape = geometry.shape
    mean = np.full(shape, float(unobserved_elevation_m))
    var = np.zeros(shape)
    diff = np.zeros(shape)
    level_of = np.full(shape, L, dtype=np.int8)
    own = min_var == min_points  # the paper's rule: the variance comes with the mean (no second pass)
    for k in range(L - 1, -1, -1):  # coarse to fine: a finer observation overwrites a coarser one
        stats = binned.levels[k]
        parent = geometry.parent_index[k]
        seen = (stats.count >= min_points).ravel()[parent]
        mean[seen] = stats.mean_z_m.ravel()[parent[seen]]
        diff[seen] = stats.max_difference_m.ravel()[parent[seen]]
        level_of[seen] = k
        enough = seen if own else (stats.count >= min_var).ravel()[parent]
        var[enough] = stats.variance_z_m2.ravel()[parent[enough]]
    return FilledStatistics(mean, var, diff, level_of)
