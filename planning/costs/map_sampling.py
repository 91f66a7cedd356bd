"""Bilinear sampling of a map layer at many (x, y) points, with points off the map clamped and flagged.

Bilinear, not nearest: J_h (eq. 9) differentiates M_h along the trajectory over two 0.1 s steps,
which at low speed is far less than a 0.5 m cell. With nearest-cell sampling the difference is 0 for
most points and then a whole cell step divided by a few centimetres — spikes that measure the grid,
not the terrain. Between cell centres the bilinear surface is continuous and reproduces a plane
exactly, so a finite difference of it is the terrain's slope along the path.

Cell values sit at cell centres (``x_min + (i + ½)·cell``). A point beyond the outermost centres but
inside the map (the outer half cell) reads the edge value: the surface is held flat there. A point
outside the map extent (half-open, as ``GridGeometry.contains``) is clamped the same way — it reads
the nearest edge value — and is flagged in ``outside``; a non-finite point reads cell (0, 0) and is
flagged too. Callers decide what a flagged point means (the cost matrix counts them per candidate).
"""

from __future__ import annotations

import numpy as np

from perception.grid_geometry import GridGeometry


class BilinearSampler:
    """The cell indices and weights of a set of points, computed once, applied to any layer of the grid.

    ``x_m``, ``y_m``: arrays of one shape (any), map frame. Every layer sampled must have the grid's
    shape (ny, nx), with nx, ny ≥ 2.
    """

    def __init__(self, geometry: GridGeometry, x_m: np.ndarray, y_m: np.ndarray):
        x = np.asarray(x_m, dtype=np.float64)
        y = np.asarray(y_m, dtype=np.float64)
        if x.shape != y.shape:
            raise ValueError(f"x and y must have one shape, got {x.shape} and {y.shape}")
        if geometry.nx < 2 or geometry.ny < 2:
            raise ValueError(f"bilinear sampling needs a grid of at least 2 × 2 cells, got {geometry.shape}")
        self.geometry = geometry
        self.shape = x.shape
        finite = np.isfinite(x) & np.isfinite(y)
        self.outside = ~(finite & geometry.contains(x, y))
        if not finite.all():  # read cell (0, 0); flagged above
            x = np.where(finite, x, geometry.x_min_m)
            y = np.where(finite, y, geometry.y_min_m)
        nx, ny = geometry.nx, geometry.ny
        inv = 1.0 / geometry.cell_m
        u = x * inv
        u -= geometry.x_min_m * inv + 0.5
        np.clip(u, 0.0, nx - 1.0, out=u)
        v = y * inv
        v -= geometry.y_min_m * inv + 0.5
        np.clip(v, 0.0, ny - 1.0, out=v)
        i0 = u.astype(np.intp)  # u ≥ 0: truncation is floor
        np.minimum(i0, nx - 2, out=i0)
        j0 = v.astype(np.intp)
        np.minimum(j0, ny - 2, out=j0)
        u -= i0
        v -= j0
        j0 *= nx
        j0 += i0
        self._base = j0.ravel()
        self._fu, self._fv = u.ravel(), v.ravel()
        self._nx = nx

    def take_rows(self, rows: np.ndarray) -> "BilinearSampler":
        """The sampler of some rows of a 2-D (m, H) point set, without recomputing indices or weights."""
        if len(self.shape) != 2:
            raise ValueError(f"take_rows needs a sampler of (m, H) points, this one has shape {self.shape}")
        rows = np.asarray(rows, dtype=np.intp)
        out = object.__new__(BilinearSampler)
        out.geometry, out._nx = self.geometry, self._nx
        out.shape = (len(rows), self.shape[1])
        out.outside = self.outside[rows]
        out._base, out._fu, out._fv = (a.reshape(self.shape)[rows].ravel() for a in (self._base, self._fu, self._fv))
        return out

    @property
    def nbytes(self) -> int:
        """Bytes of the indices, weights and flags kept."""
        return self._base.nbytes + self._fu.nbytes + self._fv.nbytes + self.outside.nbytes

    @property
    def outside_count(self) -> int:
        return int(np.count_nonzero(self.outside))

    def sample(self, layer: np.ndarray) -> np.ndarray:
        """The layer's bilinear value at every point, float64, in the points' shape."""
        if layer.shape != self.geometry.shape:
            raise ValueError(f"layer shape {layer.shape} is not the grid's {self.geometry.shape}")
        flat = np.asarray(layer, dtype=np.float64).ravel()
        b, nx, fu = self._base, self._nx, self._fu
        low = flat.take(b)  # (i0, j0) … lerp along x on both rows, then along y
        low_x = flat.take(b + 1)
        low_x -= low
        low_x *= fu
        low += low_x
        high = flat.take(b + nx)
        high_x = flat.take(b + nx + 1)
        high_x -= high
        high_x *= fu
        high += high_x
        high -= low
        high *= self._fv
        low += high
        out = low
        return out.reshape(self.shape)


def sample_layer(layer: np.ndarray, geometry: GridGeometry, x_m: np.ndarray, y_m: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """One layer at the points: (values, outside mask), both in the points' shape."""
    sampler = BilinearSampler(geometry, x_m, y_m)
    return sampler.sample(layer), sampler.outside
