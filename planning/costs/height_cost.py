"""Terrain height cost J_h (paper §4.1 a, eqs. 9–10).

    C_h^k = (μ_z(G_{k+1}) − μ_z(G_{k−1})) / |G_{k+1} − G_{k−1}|        (9)
    J_h   = Σ_k C_h^k / H                                              (10)

μ_z is M_h sampled bilinearly at the trajectory points (map_sampling.py). Decisions:
- magnitude: the paper sums the signed slope, so a climb and a descent of one hill cancel; DESIGN §2
  says use |C_h^k| — an undulating path then costs what it shakes.
- ends: eq. 9 needs both neighbours; the first and last points take the one-sided difference, so
  every one of the H points has a C_h and eq. 10's mean is over H, as written.
- standstill: where |G_{k+1} − G_{k−1}| < min_chord_m the vehicle does not move and C_h^k = 0.
"""

from __future__ import annotations

import numpy as np

from planning.costs.cost_config import HeightCostConfig


def point_slopes(height_m: np.ndarray, x_m: np.ndarray, y_m: np.ndarray,
                 config: HeightCostConfig = HeightCostConfig()) -> np.ndarray:
    """|C_h^k| of every point, (m, H) with H ≥ 2: central differences inside, one-sided at the ends."""
    h, x, y = (np.asarray(a, dtype=np.float64) for a in (height_m, x_m, y_m))
    if h.ndim != 2 or h.shape[1] < 2:
        raise ValueError(f"height cost needs (m, H ≥ 2) arrays, got {h.shape}")
    dh = np.empty_like(h)
    chord = np.empty_like(h)
    dh[:, 1:-1] = h[:, 2:] - h[:, :-2]
    chord[:, 1:-1] = _norm(x[:, 2:] - x[:, :-2], y[:, 2:] - y[:, :-2])
    dh[:, 0], dh[:, -1] = h[:, 1] - h[:, 0], h[:, -1] - h[:, -2]
    chord[:, 0] = _norm(x[:, 1] - x[:, 0], y[:, 1] - y[:, 0])
    chord[:, -1] = _norm(x[:, -1] - x[:, -2], y[:, -1] - y[:, -2])
    moving = chord >= config.min_chord_m
    np.abs(dh, out=dh)
    dh /= np.maximum(chord, config.min_chord_m)
    dh *= moving
    return dh


def _norm(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    return np.sqrt(dx * dx + dy * dy)  # np.hypot is ~20× slower and the overflow it guards against cannot occur


def height_cost(height_m: np.ndarray, x_m: np.ndarray, y_m: np.ndarray,
                config: HeightCostConfig = HeightCostConfig()) -> np.ndarray:
    """J_h of each candidate, (m,): the mean |slope| along it (dimensionless, rise over run)."""
    return point_slopes(height_m, x_m, y_m, config).mean(axis=1)
