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
    flat_x, flat_y = f[..., 0], f[..., 1]
    order = [0]
    gap = _distance_to(flat_x, flat_y, 0)
    gap[0] = -1.0
    while len(order) < n:
        k = int(np.argmax(gap))
        if gap[k] <= tolerance_m:
            break
        order.append(k)
        np.minimum(gap, _distance_to(flat_x, flat_y, k), out=gap)
        gap[k] = -1.0
    return np.asarray(order, dtype=np.intp)


def _distance_to(x: np.ndarray, y: np.ndarray, k: int) -> np.ndarray:
    dx, dy = x - x[k], y - y[k]
    return np.sqrt((dx * dx + dy * dy).max(axis=1))
