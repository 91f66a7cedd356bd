"""The output of one perception step: the paper's maps on one grid, in the map frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.cell_statistics import BinnedCloud
from perception.ego_state import EgoState
from perception.grid_geometry import GridGeometry

LAYER_NAMES = ("elevation_m", "roughness_m2", "obstacle", "potential", "momentum")


@dataclass(frozen=True)
class MapStack:
    """All arrays (rows = y, cols = x) of the fine grid, float64 unless noted, with no NaN."""

    stamp_ns: int
    geometry: GridGeometry
    ego: EgoState
    elevation_m: np.ndarray  # M_h, eq. 1
    roughness_m2: np.ndarray  # M_r, eq. 2
    obstacle: np.ndarray  # M_o, uint8
    potential: np.ndarray  # M_f, eqs. 3–5
    momentum: np.ndarray  # M_u, eqs. 6–7
    max_difference_m: np.ndarray  # ε of each cell (what M_o thresholds)
    observed_level: np.ndarray  # int8: resolution level the cell's values came from; == levels: pre-filled
    guide_point_xy_m: np.ndarray  # (2,) p_goal in the map frame
    guide_kind: str
    binned: BinnedCloud  # the per-level statistics and the point counts

    def layer(self, name: str) -> np.ndarray:
        if name not in LAYER_NAMES:
            raise KeyError(f"unknown map layer {name!r}; layers: {', '.join(LAYER_NAMES)}")
        return getattr(self, name)

    @property
    def unobserved(self) -> np.ndarray:
        return self.observed_level == self.geometry.levels

    def network_input(self) -> np.ndarray:
        """The 4-channel stack of §3.2 (M_h, M_r, M_f, M_u), (4, ny, nx) float32."""
        return np.stack([self.elevation_m, self.roughness_m2, self.potential, self.momentum]).astype(np.float32)
