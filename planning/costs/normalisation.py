"""Normalisation of the (m, 4) cost columns (see NormalisationConfig for the reasoning and modes)."""

from __future__ import annotations

import numpy as np

from planning.costs.cost_config import NormalisationConfig


def normalise(raw: np.ndarray, valid: np.ndarray, config: NormalisationConfig = NormalisationConfig()) -> np.ndarray:
    """The normalised (m, 4) costs; rows not ``valid`` are +inf. ``raw`` (m, 4) in (J_h, J_r, J_Γ, J_s)."""
    scales = np.asarray(config.scales)
    out = np.full(raw.shape, np.inf)
    rows = raw[valid]
    if config.mode == "none":
        out[valid] = rows
    elif config.mode == "scale":
        out[valid] = rows / scales
    elif len(rows):  # minmax
        lo = rows.min(axis=0)
        spread = np.maximum(rows.max(axis=0) - lo, config.min_range_fraction * scales)
        out[valid] = (rows - lo) / spread
    return out
