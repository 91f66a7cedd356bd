"""Null cells of the finest grid read from the next coarser grid (paper §3.1 a).

"If the grid map with the highest resolution has a null cell, the value is read from the lower
resolution map. The lowest resolution grid map is initialized with blank values to ensure that
there are no null values." Reading level by level from coarse to fine is the same as taking, for
each fine cell, the finest level at which the cell (or the block holding it) has points; the
coarsest level's nulls hold the pre-fill. ``observed_level`` records which level each value came
from: 0 … L−1, or L where no level saw the cell (the pre-fill).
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
    variance_z_m2: np.ndarray
    max_difference_m: np.ndarray
    observed_level: np.ndarray  # int8: level the value came from; == levels where pre-filled


def fill_from_coarser(binned: BinnedCloud, geometry: GridGeometry, min_points: int,
                      unobserved_elevation_m: float) -> FilledStatistics:
    L = geometry.levels
    shape = geometry.shape
    mean = np.full(shape, float(unobserved_elevation_m))
    var = np.zeros(shape)
    diff = np.zeros(shape)
    level_of = np.full(shape, L, dtype=np.int8)
    for k in range(L - 1, -1, -1):  # coarse to fine: a finer observation overwrites a coarser one
        stats = binned.levels[k]
        parent = geometry.parent_index[k]
        seen = (stats.count >= min_points).ravel()[parent]
        mean[seen] = stats.mean_z_m.ravel()[parent[seen]]
        var[seen] = stats.variance_z_m2.ravel()[parent[seen]]
        diff[seen] = stats.max_difference_m.ravel()[parent[seen]]
        level_of[seen] = k
    return FilledStatistics(mean, var, diff, level_of)
