"""Where a vehicle is on its route the first time it is looked for (engaged, or the service restarted, mid-route)."""

from __future__ import annotations

import numpy as np

SAME_PLACE_M = 2.0  # route points this much farther than the nearest count as just as near


def earliest_nearest(distances_m: np.ndarray, tolerance_m: float = SAME_PLACE_M) -> int:
    """Index (in route order) of the nearest point of the earliest pass of the route by the vehicle that comes
    within ``tolerance_m`` of the nearest distance — a pass: a run of consecutive route points that near.

    The nearest alone is not enough where the route passes the vehicle twice — a loop ending where it started
    has its goal at its start, and the nearest point could be the goal (arrived before leaving); where two
    passes are as near, the earlier one is where the vehicle is. ValueError for no or non-finite distances."""
    d = np.asarray(distances_m, dtype=np.float64)
    if d.ndim != 1 or len(d) == 0 or not np.all(np.isfinite(d)):
        raise ValueError(f"distances to the route must be a non-empty finite vector, got shape {d.shape}")
    near = d <= d.min() + tolerance_m
    first = int(np.argmax(near))
    leaves = np.flatnonzero(~near[first:])  # where the first pass ends (none: it runs to the route's end)
    end = first + (int(leaves[0]) if len(leaves) else len(d) - first)
    return first + int(np.argmin(d[first:end]))
