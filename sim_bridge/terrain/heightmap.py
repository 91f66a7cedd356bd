"""A regular heightmap on the world (local UTM) frame.

Samples are *vertices*: ``heights_m[j, i]`` is the ground height at
``x = origin_x + i * cell_m, y = origin_y + j * cell_m`` (row = y, column = x).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Heightmap:
    heights_m: np.ndarray  # (ny, nx) float32
    cell_m: float
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0

    def __post_init__(self) -> None:
        h = self.heights_m
        if h.ndim != 2 or min(h.shape) < 2:
            raise ValueError(f"heightmap must be a 2-D array of at least 2x2 samples, got shape {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ValueError(f"heightmap holds {int(np.count_nonzero(~np.isfinite(h)))} non-finite samples")
        if not (self.cell_m > 0):
            raise ValueError(f"heightmap cell size must be > 0 m, got {self.cell_m}")

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights_m.shape

    @property
    def size_x_m(self) -> float:
        return (self.heights_m.shape[1] - 1) * self.cell_m

    @property
    def size_y_m(self) -> float:
        return (self.heights_m.shape[0] - 1) * self.cell_m

    def contains(self, x_m, y_m, margin_m: float = 0.0):
        """True where (x, y) lies inside the map, at least ``margin_m`` from its edge."""
        x = np.asarray(x_m) - self.origin_x_m
        y = np.asarray(y_m) - self.origin_y_m
        return (x >= margin_m) & (x <= self.size_x_m - margin_m) & (y >= margin_m) & (y <= self.size_y_m - margin_m)

    def height_at(self, x_m, y_m) -> np.ndarray:
        """Ground height at world (x, y) on the triangulated surface; NaN outside the map.

        Each cell is split along the diagonal from (i+1, j) to (i, j+1) — the split Bullet's
        heightfield uses — so this is exactly the surface the simulated vehicle and LiDAR touch.
        """
        x = np.asarray(x_m, dtype=np.float64)
        y = np.asarray(y_m, dtype=np.float64)
        fx = (x - self.origin_x_m) / self.cell_m
        fy = (y - self.origin_y_m) / self.cell_m
        ny, nx = self.heights_m.shape
        inside = (fx >= 0) & (fx <= nx - 1) & (fy >= 0) & (fy <= ny - 1)
        i = np.clip(np.floor(np.nan_to_num(fx)).astype(np.int64), 0, nx - 2)
        j = np.clip(np.floor(np.nan_to_num(fy)).astype(np.int64), 0, ny - 2)
        u = np.clip(fx - i, 0.0, 1.0)
        v = np.clip(fy - j, 0.0, 1.0)
        h = self.heights_m
        h00, h10, h01, h11 = h[j, i], h[j, i + 1], h[j + 1, i], h[j + 1, i + 1]
        lower = u + v <= 1.0
        z_lower = h00 + u * (h10 - h00) + v * (h01 - h00)
        z_upper = h11 + (1.0 - u) * (h01 - h11) + (1.0 - v) * (h10 - h11)
        return np.where(inside, np.where(lower, z_lower, z_upper), np.nan)

    def slope_at(self, x_m, y_m) -> np.ndarray:
        """Magnitude of the terrain gradient (rise over run) at (x, y), by central differences."""
        d = self.cell_m
        gx = (self.height_at(np.asarray(x_m) + d, y_m) - self.height_at(np.asarray(x_m) - d, y_m)) / (2 * d)
        gy = (self.height_at(x_m, np.asarray(y_m) + d) - self.height_at(x_m, np.asarray(y_m) - d)) / (2 * d)
        return np.hypot(gx, gy)

    def grid_xy(self) -> tuple[np.ndarray, np.ndarray]:
        """World x (columns) and y (rows) coordinate vectors of the samples."""
        ny, nx = self.heights_m.shape
        return self.origin_x_m + np.arange(nx) * self.cell_m, self.origin_y_m + np.arange(ny) * self.cell_m
