"""Smoothness cost J_s (paper §4.1 d, eq. 14).

    J_s = Σ_{n=2}^{N} (κ_{n−1}² + κ_n²) Δs_n / 2                        (14)

The trapezoid integral of κ² over arc length (unit 1/m): Δs_n = |G_n − G_{n−1}|, the straight
distance between adjacent samples (at 0.1 s the chord and the arc differ by < 0.01 % for κ ≤ 0.2 /m
at 8 m/s). κ is the candidate's own curvature (the primitives carry it), not re-derived from the
points, so it is the curvature the vehicle is commanded to drive.
"""

from __future__ import annotations

import numpy as np


def step_lengths(x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """Δs_n between adjacent points, (m, H − 1)."""
    dx, dy = np.diff(x_m, axis=1), np.diff(y_m, axis=1)
    return np.sqrt(dx * dx + dy * dy)  # np.hypot is ~20× slower and guards against an overflow that cannot occur


def smoothness_cost(curvature_per_m: np.ndarray, x_m: np.ndarray, y_m: np.ndarray,
                    steps_m: np.ndarray | None = None) -> np.ndarray:
    """J_s of each candidate, (m,) in 1/m. ``steps_m``: precomputed Δs (m, H − 1), or None to compute."""
    k2 = np.square(np.asarray(curvature_per_m, dtype=np.float64))
    if k2.ndim != 2 or k2.shape[1] < 2:
        raise ValueError(f"smoothness cost needs (m, H ≥ 2) arrays, got {k2.shape}")
    ds = step_lengths(x_m, y_m) if steps_m is None else steps_m
    return np.einsum("mh,mh->m", 0.5 * (k2[:, 1:] + k2[:, :-1]), ds)
