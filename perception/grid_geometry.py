"""The map grid: cell index of a point, cell centres, and the cells of each coarser level.

Arrays are (rows = y, columns = x), like the heightmap: ``a[j, i]`` is the cell whose x covers
``[x_min + i·cell, x_min + (i+1)·cell)`` and whose y covers ``[y_min + j·cell, ...)``. The extent is
half-open: a point on the upper edge is outside. Level k has cells ``level_factors[k]`` times larger,
aligned with the fine grid, so its statistics are exact sums over blocks of fine cells.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from perception.map_config import GridConfig


@dataclass(frozen=True)
class GridGeometry:
    x_min_m: float
    y_min_m: float
    cell_m: float
    nx: int
    ny: int
    level_factors: tuple[int, ...]

    @classmethod
    def from_config(cls, cfg: GridConfig) -> "GridGeometry":
        return cls(cfg.x_min_m, cfg.y_min_m, cfg.cell_m, int(round((cfg.x_max_m - cfg.x_min_m) / cfg.cell_m)),
                   int(round((cfg.y_max_m - cfg.y_min_m) / cfg.cell_m)), tuple(cfg.level_factors))

    @property
    def shape(self) -> tuple[int, int]:
        return self.ny, self.nx

    @property
    def levels(self) -> int:
        return len(self.level_factors)

    @property
    def x_max_m(self) -> float:
        return self.x_min_m + self.nx * self.cell_m

    @property
    def y_max_m(self) -> float:
        return self.y_min_m + self.ny * self.cell_m

    def level_shape(self, level: int) -> tuple[int, int]:
        f = self.level_factors[level]
        return self.ny // f, self.nx // f

    def level_cell_m(self, level: int) -> float:
        return self.cell_m * self.level_factors[level]

    @cached_property
    def centres_xy(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) of every fine cell centre, each (ny, nx) float64."""
        x = self.x_min_m + (np.arange(self.nx) + 0.5) * self.cell_m
        y = self.y_min_m + (np.arange(self.ny) + 0.5) * self.cell_m
        return np.meshgrid(x, y)

    def edges(self, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Cell edges along x and y at ``level`` (the bins a histogram of the same grid would use)."""
        ny, nx = self.level_shape(level)
        c = self.level_cell_m(level)
        return self.x_min_m + np.arange(nx + 1) * c, self.y_min_m + np.arange(ny + 1) * c

    def contains(self, x_m, y_m) -> np.ndarray:
        x, y = np.asarray(x_m), np.asarray(y_m)
        return (x >= self.x_min_m) & (x < self.x_max_m) & (y >= self.y_min_m) & (y < self.y_max_m)

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row j, column i) of the fine cell holding (x, y); ValueError outside the grid."""
        if not bool(self.contains(x_m, y_m)):
            raise ValueError(f"point ({x_m}, {y_m}) is outside the map [{self.x_min_m}, {self.x_max_m}) × "
                             f"[{self.y_min_m}, {self.y_max_m})")
        return int((y_m - self.y_min_m) // self.cell_m), int((x_m - self.x_min_m) // self.cell_m)

    @cached_property
    def parent_index(self) -> tuple[np.ndarray, ...]:
        """For each level, the flat index (into that level's grid) of the cell holding each fine cell, (ny, nx)."""
        j, i = np.indices(self.shape)
        out = []
        for level, f in enumerate(self.level_factors):
            nx_l = self.level_shape(level)[1]
            out.append((j // f) * nx_l + (i // f))
        return tuple(out)
