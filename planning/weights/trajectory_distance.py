"""d(Γ_k, Γ̃_pre) (paper eq. 16): the mean Euclidean distance between the H points of each candidate and
the H points of the predicted human-like trajectory, point h against point h (the same time)."""

from __future__ import annotations

import numpy as np


def trajectory_distances(candidates_xy: np.ndarray, predicted_xy: np.ndarray) -> np.ndarray:
    """(m,) d_k = (1/H) Σ_h ‖Γ_k^h − Γ̃_pre^h‖₂ for candidates (m, H, 2) and a prediction (H, 2) — or
    (m, H, 2): the prediction's point matched to each candidate's point h (arc-length alignment).

    A shape mismatch or a non-finite prediction raises ValueError naming it; a candidate with a
    non-finite point gets d = +inf (its probability must then be 0 — it is never valid to select)."""
    c = np.asarray(candidates_xy, dtype=np.float64)
    p = np.asarray(predicted_xy, dtype=np.float64)
    if c.ndim != 3 or c.shape[2] != 2:
        raise ValueError(f"candidates must be (m, H, 2), got {c.shape}")
    if p.shape not in (c.shape[1:], c.shape):
        raise ValueError(f"the prediction must be (H, 2) = {c.shape[1:]} like the candidates (or {c.shape}), "
                         f"got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"the prediction holds {int(np.count_nonzero(~np.isfinite(p)))} non-finite values")
    d = np.sqrt(np.sum((c - p) ** 2, axis=2)).mean(axis=1)
    return np.where(np.isfinite(d), d, np.inf)
