"""The guide point p_goal (paper §3.1 c): where the global route leaves the current map.

"The guide point p_i denotes the intersection between the global reference trajectory and the
boundary established by the vehicle's current environmental maps." We follow the route forward from
its point nearest the ego and take the first crossing of the map boundary after that point (the
route may enter the map first if the ego is off it). If the route ends inside the map, its end is
the guide point (the destination is in view); if it never touches the map, the guide point is the
map point nearest to the route's nearest point, so the field still pulls toward the route.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.grid_geometry import GridGeometry


@dataclass(frozen=True)
class GuidePoint:
    xy_m: np.ndarray  # (2,) map frame
    kind: str  # "exit" | "route_end" | "off_map"


def guide_point(route_map_xy: np.ndarray, geometry: GridGeometry) -> GuidePoint:
    """``route_map_xy``: the route polyline (M × 2, M ≥ 2) already in the map frame."""
    r = np.asarray(route_map_xy, dtype=np.float64)
    # Inside the half-open extent by a hair, so the guide point always falls in a map cell.
    eps = 1e-6 * geometry.cell_m
    lo = np.array([geometry.x_min_m, geometry.y_min_m])
    hi = np.array([geometry.x_max_m - eps, geometry.y_max_m - eps])
    start_seg, start_t = _nearest_on_polyline(r, np.zeros(2))
    start = r[start_seg] + start_t * (r[start_seg + 1] - r[start_seg])
    touched = False
    a = start
    for k in range(start_seg, len(r) - 1):
        b = r[k + 1]
        t_in, t_out = _clip_segment(a, b, lo, hi)
        if t_in <= t_out:  # this piece of the route runs through the map
            touched = True
            if t_out < 1.0:  # ... and its end lies outside: the route leaves the map here
                return GuidePoint(a + t_out * (b - a), "exit")
        a = b
    if touched:
        return GuidePoint(r[-1].copy(), "route_end")
    return GuidePoint(np.clip(start, lo, hi), "off_map")


def _nearest_on_polyline(r: np.ndarray, p: np.ndarray) -> tuple[int, float]:
    a, b = r[:-1], r[1:]
    ab = b - a
    len2 = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
    d2 = np.sum((a + t[:, None] * ab - p) ** 2, axis=1)
    k = int(np.argmin(d2))
    return k, float(t[k])


def _clip_segment(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
    """Liang–Barsky: the parameter range [t_in, t_out] ⊂ [0, 1] of segment a→b inside the box (empty: t_in > t_out)."""
    t_in, t_out = 0.0, 1.0
    d = b - a
    for axis in range(2):
        if d[axis] == 0.0:
            if not lo[axis] <= a[axis] <= hi[axis]:
                return 1.0, 0.0
            continue
        t0, t1 = (lo[axis] - a[axis]) / d[axis], (hi[axis] - a[axis]) / d[axis]
        t_in, t_out = max(t_in, min(t0, t1)), min(t_out, max(t0, t1))
    return t_in, t_out
