"""Distance from many points to the route polyline, and the route's direction there (for J_Γ, eq. 13).

Brute force (every point × every segment) costs ~10 ms for 1,000 candidates, so the nearest segment
is looked up on a grid: the route (cropped to the lookup extent: the map plus a margin) is resampled
to segments of about ``route_step_m`` (``_densify``), rasterised with each cell holding the id of a segment
through it, and a Euclidean distance transform (scipy.ndimage) gives every cell its nearest route
cell. A point takes the segment of its cell and the ``refine_segments`` either side, and its distance
is the exact distance to the nearest of those — exact wherever the true nearest segment is within
that window (a straight route: always; near sharp corners of the route within the cell's
quantisation). Measured on a 30 m-radius bend (tests/costs/test_deviation_cost.py): equal to the
resampled route's exact distance within 3 m of it, ≤ 2 cm more at 3–5 m, ≤ 15 cm more up to 40 m away —
errors in the part of J_Γ that only ranks candidates that are all far off the route. The direction is that segment's, in the route's order of travel.

If the route does not pass through the lookup extent at all (the vehicle far off its route), the
lookup falls back to brute force over the segments that can be nearest to the extent and says so
(``fallback``): slower, still exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from planning.costs.cost_config import CostInputError

CORNER_RAD = np.deg2rad(10.0)  # a vertex turning more than this is a corner of the route, kept exactly


@dataclass(frozen=True)
class RouteLookup:
    start_xy: np.ndarray  # (S, 2) segment starts (densified route)
    delta_xy: np.ndarray  # (S, 2) segment vectors
    inv_len2: np.ndarray  # (S,) 1/|segment|²
    heading_rad: np.ndarray  # (S,) direction of travel of each segment
    nearest_segment: np.ndarray | None  # (ny, nx) segment id per lookup cell; None: brute force (fallback)
    x_min_m: float
    y_min_m: float
    cell_m: float
    window: int

    def __post_init__(self) -> None:
        for name, column in (("_ax", self.start_xy[:, 0]), ("_ay", self.start_xy[:, 1]), ("_dx", self.delta_xy[:, 0]),
                             ("_dy", self.delta_xy[:, 1])):
            object.__setattr__(self, name, np.ascontiguousarray(column))

    @property
    def fallback(self) -> bool:
        return self.nearest_segment is None

    @classmethod
    def build(cls, route_map_xy: np.ndarray, extent_m: tuple[float, float, float, float], cell_m: float,
              window: int, densify_m: float | None = None) -> "RouteLookup":
        """``route_map_xy``: (M ≥ 2, 2) polyline in the map frame, in the order of travel;
        ``extent_m``: (x_min, y_min, x_max, y_max) the lookup grid covers."""
        r = _validated(route_map_xy)
        x0, y0, x1, y1 = extent_m
        a, b = r[:-1], r[1:]
        crosses = (np.maximum(a[:, 0], b[:, 0]) >= x0) & (np.minimum(a[:, 0], b[:, 0]) <= x1) & \
                  (np.maximum(a[:, 1], b[:, 1]) >= y0) & (np.minimum(a[:, 1], b[:, 1]) <= y1)
        if not crosses.any():
            return cls._brute_force(r, extent_m, cell_m, window)
        hit = np.flatnonzero(crosses)
        first, last = max(hit[0] - 1, 0), min(hit[-1] + 1, len(a) - 1)
        dense = _densify(r[first:last + 2], densify_m or cell_m)
        nx = max(int(np.ceil((x1 - x0) / cell_m)), 1)
        ny = max(int(np.ceil((y1 - y0) / cell_m)), 1)
        start, delta = dense[:-1], np.diff(dense, axis=0)
        # Each segment marks the cells under its start and its midpoint (spacing ≤ cell/2).
        ids = np.arange(len(start))
        marks = np.concatenate([start, start + 0.5 * delta, dense[-1:]])
        mark_ids = np.concatenate([ids, ids, ids[-1:]])
        i = np.floor((marks[:, 0] - x0) / cell_m).astype(np.intp)
        j = np.floor((marks[:, 1] - y0) / cell_m).astype(np.intp)
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        if not inside.any():  # a segment crosses a corner of the extent between marks
            return cls._brute_force(r, extent_m, cell_m, window)
        label = np.full((ny, nx), -1, dtype=np.intp)
        label[j[inside], i[inside]] = mark_ids[inside]
        nearest = ndimage.distance_transform_edt(label < 0, return_distances=False, return_indices=True)
        return cls._of(start, delta, label[nearest[0], nearest[1]], x0, y0, cell_m, window)

    @classmethod
    def _brute_force(cls, r, extent_m, cell_m, window) -> "RouteLookup":
        # Any point of the extent is within R (the half diagonal) of its centre c, so its nearest segment
        # is within dist(c, route) + 2R of c: the other segments can never be nearest.
        x0, y0, x1, y1 = extent_m
        c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        radius = 0.5 * np.hypot(x1 - x0, y1 - y0)
        a, d = r[:-1], np.diff(r, axis=0)
        dist = np.sqrt(_segment_d2(c[None, :], a, d, 1.0 / np.einsum("ij,ij->i", d, d))[0])
        keep = dist <= dist.min() + 2.0 * radius
        return cls._of(a[keep], d[keep], None, x0, y0, cell_m, window)

    @classmethod
    def _of(cls, start, delta, nearest, x0, y0, cell_m, window) -> "RouteLookup":
        return cls(start, delta, 1.0 / np.einsum("ij,ij->i", delta, delta), np.arctan2(delta[:, 1], delta[:, 0]),
                   nearest, float(x0), float(y0), float(cell_m), int(window))

    def query(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance_m, route_heading_rad) at every point, each in the points' shape (finite points only)."""
        shape = np.shape(x_m)
        px, py = np.ravel(x_m), np.ravel(y_m)
        if self.nearest_segment is None:
            seg = self._brute_nearest(px, py)
            best_d2 = self._d2_to(seg, px, py)
        else:
            ny, nx = self.nearest_segment.shape
            i = np.clip(((px - self.x_min_m) / self.cell_m).astype(np.intp), 0, nx - 1)
            j = np.clip(((py - self.y_min_m) / self.cell_m).astype(np.intp), 0, ny - 1)
            centre = self.nearest_segment.take(j * nx + i)
            last = len(self.start_xy) - 1
            seg, best_d2 = centre, None
            for w in range(-self.window, self.window + 1):
                k = np.clip(centre + w, 0, last) if w else centre
                d2 = self._d2_to(k, px, py)
                if best_d2 is None:
                    seg, best_d2 = k, d2
                else:
                    better = d2 < best_d2
                    np.copyto(best_d2, d2, where=better)
                    np.copyto(seg, k, where=better)
        return np.sqrt(best_d2).reshape(shape), self.heading_rad[seg].reshape(shape)

    def _d2_to(self, k: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Squared distance of each point to its segment k (1-D takes: ~5× faster than (P, 2) fancy indexing)."""
        ax = px - self._ax.take(k)
        ay = py - self._ay.take(k)
        dx, dy = self._dx.take(k), self._dy.take(k)
        t = ax * dx
        t += ay * dy
        t *= self.inv_len2.take(k)
        np.clip(t, 0.0, 1.0, out=t)
        ax -= t * dx
        ay -= t * dy
        ax *= ax
        ay *= ay
        ax += ay
        return ax

    def _brute_nearest(self, px, py) -> np.ndarray:
        d2 = _segment_d2(np.column_stack([px, py]), self.start_xy, self.delta_xy, self.inv_len2)
        return np.argmin(d2, axis=1)


def _validated(route_map_xy) -> np.ndarray:
    r = np.asarray(route_map_xy, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 2 or len(r) < 2:
        raise CostInputError(f"route must be an M × 2 polyline with M ≥ 2, got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise CostInputError(f"route holds {int(np.count_nonzero(~np.isfinite(r)))} non-finite coordinates")
    step = np.hypot(*np.diff(r, axis=0).T)
    r = r[np.concatenate([[True], step > 1e-9])]  # repeated points have no direction
    if len(r) < 2:
        raise CostInputError("route has zero length: all its points coincide")
    return r


def _densify(r: np.ndarray, step_m: float) -> np.ndarray:
    """The polyline resampled at a uniform arc-length spacing of at most ``step_m`` between its corners.

    Vertices where the route turns by more than CORNER_RAD are kept exactly; between them the points are
    equally spaced along the route, so a dense route (a GPS track every 0.3 m) and a sparse one (a
    waypoint every 20 m) both become segments of about ``step_m``, which the lookup's window of
    ±refine_segments relies on. A smooth bend is cut by at most step²·κ/8 (1 m at κ = 0.2 /m: 2.5 cm).
    """
    d = np.diff(r, axis=0)
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    s = np.concatenate([[0.0], np.cumsum(length)])
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(heading))))
    corner = np.concatenate([[0], np.flatnonzero(turn > CORNER_RAD) + 1, [len(r) - 1]])
    stretch = np.diff(s[corner])
    parts = np.maximum(np.ceil(stretch / step_m - 1e-9).astype(np.intp), 1)
    k = np.repeat(np.arange(len(parts)), parts)
    frac = (np.arange(parts.sum()) - np.repeat(np.cumsum(parts) - parts, parts)) / np.repeat(parts, parts)
    targets = np.append(s[corner][k] + frac * stretch[k], s[-1])
    return np.column_stack([np.interp(targets, s, r[:, 0]), np.interp(targets, s, r[:, 1])])


def _segment_d2(p, a, d, inv_len2) -> np.ndarray:
    """Squared distance of every point (P, 2) to every segment (S): (P, S)."""
    ax = p[:, 0:1] - a[None, :, 0]
    ay = p[:, 1:2] - a[None, :, 1]
    t = np.clip((ax * d[None, :, 0] + ay * d[None, :, 1]) * inv_len2[None, :], 0.0, 1.0)
    ex, ey = ax - t * d[None, :, 0], ay - t * d[None, :, 1]
    return ex * ex + ey * ey
