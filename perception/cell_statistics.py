"""Per-cell statistics of a point cloud at every resolution (paper §3.1 a–c).

For each grid cell G the z values of the points projected onto it give the mean μ_z^G (eq. 1), the
mean square deviation δ_z^G (eq. 2, the population variance) and the maximum difference
ε_z^G = max z − min z (§3.1 c). The finest level is computed from the points in one pass of
``np.bincount`` / ``np.maximum.at`` (float64 accumulators); each coarser level is the exact block
reduction of the finer sums — a coarse cell is the union of its fine cells — so the points are binned once.

A point with any non-finite coordinate is dropped and counted; so is a finite point outside the extent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.grid_geometry import GridGeometry


@dataclass(frozen=True)
class LevelStatistics:
    """One resolution. Arrays are (rows = y, cols = x) of that level; cells without points hold NaN."""

    cell_m: float
    count: np.ndarray  # int64
    mean_z_m: np.ndarray  # eq. 1
    variance_z_m2: np.ndarray  # eq. 2
    max_difference_m: np.ndarray  # ε: max z − min z

    def observed(self, min_points: int = 1) -> np.ndarray:
        return self.count >= min_points


@dataclass(frozen=True)
class BinnedCloud:
    levels: tuple[LevelStatistics, ...]  # finest first
    points_in: int
    points_used: int
    dropped_non_finite: int
    dropped_outside: int


def bin_cloud(points_xyz: np.ndarray, geometry: GridGeometry) -> BinnedCloud:
    """Statistics of ``points_xyz`` (N × 3, map frame) at every level of ``geometry``."""
    if points_xyz.ndim != 2 or points_xyz.shape[1] != 3:
        raise ValueError(f"point cloud must be N × 3, got shape {points_xyz.shape}")
    return bin_coordinates(np.ascontiguousarray(points_xyz.T), geometry)


def bin_coordinates(xyz: np.ndarray, geometry: GridGeometry) -> BinnedCloud:
    """As ``bin_cloud`` for coordinates stored as rows (3 × N, each row contiguous: the fast layout)."""
    if xyz.ndim != 2 or xyz.shape[0] != 3:
        raise ValueError(f"coordinates must be 3 × N, got shape {xyz.shape}")
    g = geometry
    n_in = xyz.shape[1]
    x, y, z = xyz
    finite = np.isfinite(x)
    finite &= np.isfinite(y)
    finite &= np.isfinite(z)
    n_finite = int(np.count_nonzero(finite))
    inv = 1.0 / g.cell_m
    # Cell coordinates in float64: a float32 point is then binned by its exact value (as a float64
    # histogram would bin it), not moved across an edge by float32 rounding. NaN compares false below.
    fx = x.astype(np.float64)
    fx -= g.x_min_m
    fx *= inv
    fy = y.astype(np.float64)
    fy -= g.y_min_m
    fy *= inv
    keep = finite
    keep &= fx >= 0
    keep &= fx < g.nx
    keep &= fy >= 0
    keep &= fy < g.ny
    size = g.nx * g.ny
    # Every point gets a flat cell index; dropped points go to one extra bin, discarded at the end.
    # This avoids gathering the kept points (three boolean-index copies cost more than all the sums).
    with np.errstate(invalid="ignore"):  # NaN / inf cast to an integer: those points are dropped anyway
        flat = fy.astype(np.intp)
        flat *= g.nx
        flat += fx.astype(np.intp)  # truncation = floor for the non-negative values kept
    np.putmask(flat, ~keep, size)
    zk = z.astype(np.float64)
    count = np.bincount(flat, minlength=size + 1)[:size]
    total = np.bincount(flat, zk, minlength=size + 1)[:size]
    total_sq = np.bincount(flat, zk * zk, minlength=size + 1)[:size]
    z_max = np.full(size + 1, -np.inf)
    z_min = np.full(size + 1, np.inf)
    with np.errstate(invalid="ignore"):  # NaN of dropped points, in the extra bin only
        np.maximum.at(z_max, flat, zk)
        np.minimum.at(z_min, flat, zk)
    z_max, z_min = z_max[:size], z_min[:size]
    used = int(count.sum())
    sums = [a.reshape(g.shape) for a in (count, total, total_sq, z_max, z_min)]
    levels = []
    for k, f in enumerate(g.level_factors):
        if k:  # the previous level's accumulators, reduced over blocks of r × r cells
            r = f // g.level_factors[k - 1]
            sums = [_reduce_blocks(a, r, op) for a, op in zip(sums, _COMBINE)]
        levels.append(_statistics(g.level_cell_m(k), *sums))
    return BinnedCloud(tuple(levels), n_in, used, n_in - n_finite, n_finite - used)


_COMBINE = (np.add, np.add, np.add, np.maximum, np.minimum)  # count, Σz, Σz², max z, min z


def _reduce_blocks(a: np.ndarray, r: int, op) -> np.ndarray:
    """``op`` over each r × r block (strided slices: far faster than a reshape reduction on small grids)."""
    out = a[0::r, 0::r].copy()
    for dj in range(r):
        for di in range(r):
            if di or dj:
                op(out, a[dj::r, di::r], out=out)
    return out


def _statistics(cell_m: float, count, total, total_sq, z_max, z_min) -> LevelStatistics:
    empty = count == 0
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = total / count
        var = total_sq / count
    var -= mean * mean  # float64 sums; z is metres around the ego, so no harmful cancellation
    np.maximum(var, 0.0, out=var)  # NaN (empty) stays NaN
    diff = z_max - z_min
    diff[empty] = np.nan
    return LevelStatistics(cell_m, count, mean, var, diff)
