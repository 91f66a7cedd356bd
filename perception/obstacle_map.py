"""The obstacle map M_o (paper §3.1 c): 1 where the cell's maximum z difference exceeds the threshold.

"If the maximum difference ε_z^G in the grid cell is bigger than the threshold, i.e. ε_z^G >
ε_threshold, then the grid cell is considered to have an obstacle." A value read from a level k
times coarser is compared with k · ε_threshold when ``scale_with_cell_size`` is set (see
ObstacleConfig); pre-filled cells (ε = 0) are never obstacles.
"""

from __future__ import annotations

import numpy as np

from perception.map_config import ObstacleConfig
from perception.multires_fill import FilledStatistics


def obstacle_map(filled: FilledStatistics, level_factors: tuple[int, ...], cfg: ObstacleConfig) -> np.ndarray:
    """M_o as uint8 (ny, nx)."""
    threshold = cfg.max_difference_threshold_m
    if cfg.scale_with_cell_size:
        factors = np.asarray((*level_factors, level_factors[-1]), dtype=np.float64)  # last: pre-filled cells
        threshold = threshold * factors[filled.observed_level]
    return (filled.max_difference_m > threshold).astype(np.uint8)
