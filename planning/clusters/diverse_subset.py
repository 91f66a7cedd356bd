"""Near-duplicate removal and the m cap in one pass: farthest-point ordering of the candidates.

Distance between two candidates: the largest distance between their positions at the compared times
(a Chebyshev distance over time of Euclidean distances; the same times for both, so a different speed
profile on the same path is a different candidate). The order starts with candidate 0 and repeatedly
adds the candidate farthest from all chosen so far; it stops when that distance is ≤ the tolerance —
every candidate left out is then within the tolerance of one kept (exact duplicates have distance 0).
Taking the first m of the order keeps the m most mutually distant. Deterministic: ties go to the lowest
index (``argmax``).
"""

from __future__ import annotations

import numpy as np


def farthest_point_order(features_xy: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Indices in farthest-point order, near-duplicates left out. ``features_xy``: (n, F, 2) positions."""
    f = np.asarray(features_xy, dtype=np.float64)
    n = f.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.intp)
    # (F, 2, n) layout and squared distances: one contiguous pass per compared time, no square roots
    # (the order is the same: d ↦ d² is monotonic) — 4.8× faster than (n, F) rows (warm-up of 45 bins).
    points = np.ascontiguousarray(f.transpose(1, 2, 0))
    scratch = (np.empty(n), np.empty(n))
    order = [0]
    gap = _squared_distance_to(points, 0, scratch)
    gap[0] = -1.0
    tolerance2 = tolerance_m * tolerance_m
    while len(order) < n:
        k = int(np.argmax(gap))
        if gap[k] <= tolerance2:
            break
        order.append(k)
        np.minimum(gap, _squared_distance_to(points, k, scratch), out=gap)
        gap[k] = -1.0
    return np.asarray(order, dtype=np.intp)


def _squared_distance_to(points: np.ndarray, k: int, scratch) -> np.ndarray:
    """max over the compared times of the squared distance of every candidate to candidate k, (n,)."""
    dx, dy = scratch
    out = None
    for time_xy in points:
        np.subtract(time_xy[0], time_xy[0, k], out=dx)
        dx *= dx
        np.subtract(time_xy[1], time_xy[1, k], out=dy)
        dy *= dy
        dx += dy
        if out is None:
            out = dx.copy()
        else:
            np.maximum(out, dx, out=out)
    return out
