"""Road roughness cost J_r (paper §4.1 b, eq. 11).

    J_r = Σ_i δ_z(G_i) / H                                             (11)

δ_z is M_r (the per-cell variance of z, m², perception/map_stack.py) sampled bilinearly at the H
trajectory points. The paper's δ_z is the cell's roughness value; we keep M_r's unit (variance, m²)
rather than taking a square root, so J_r is linear in the map the network also sees.
"""

from __future__ import annotations

import numpy as np


def roughness_cost(roughness_m2: np.ndarray) -> np.ndarray:
    """J_r of each candidate, (m,) in m²: the mean of M_r sampled at its points, ``roughness_m2`` (m, H)."""
    r = np.asarray(roughness_m2, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] < 1:
        raise ValueError(f"roughness cost needs (m, H ≥ 1) samples, got {r.shape}")
    return r.mean(axis=1)
