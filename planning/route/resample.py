"""A route polyline resampled at a uniform arc-length step (the route planner and the simulated human)."""

from __future__ import annotations

import numpy as np


def arc_lengths(xy_m) -> np.ndarray:
    """Cumulative arc length (m) at each point of a polyline (K, 2), 0 at the first."""
    xy = np.asarray(xy_m, dtype=np.float64)
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])


def resample_route(route_xy_m, step_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(s (K,), xy (K, 2)): the route at arc lengths 0, …, L with spacing ≤ ``step_m``, both ends kept.
    ValueError for a non-finite or degenerate polyline (fewer than 2 points, zero length)."""
    r = np.asarray(route_xy_m, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 2 or len(r) < 2 or not np.all(np.isfinite(r)):
        raise ValueError(f"route must be a finite K × 2 polyline with K ≥ 2, got shape {r.shape}")
    s = arc_lengths(r)
    if s[-1] <= 0:
        raise ValueError("route has zero length")
    grid = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1] / step_m)) + 1))
    return grid, np.column_stack([np.interp(grid, s, r[:, 0]), np.interp(grid, s, r[:, 1])])
