"""Terrain height cost J_h (paper §4.1 a, eqs. 9–10).

    C_h^k = (μ_z(G_{k+1}) − μ_z(G_{k−1})) / |G_{k+1} − G_{k−1}|        (9)
    J_h   = Σ_k C_h^k / H                                              (10)

μ_z is M_h sampled bilinearly at the trajectory points (map_sampling.py). Decisions:
- magnitude: the paper sums the signed slope, so a climb and a descent of one hill cancel; docs/design.md §2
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
    return slopes_over_chords(h, chord_lengths(x, y), config)


def chord_lengths(x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """|G_{k+1} − G_{k−1}| of eq. 9 at every point, (m, H): one-sided at the ends (geometry only, so a
    fixed candidate set computes it once: planning/costs/prepared_candidates.py)."""
    chord = np.empty_like(x_m)
    chord[:, 1:-1] = _norm(x_m[:, 2:] - x_m[:, :-2], y_m[:, 2:] - y_m[:, :-2])
    chord[:, 0] = _norm(x_m[:, 1] - x_m[:, 0], y_m[:, 1] - y_m[:, 0])
    chord[:, -1] = _norm(x_m[:, -1] - x_m[:, -2], y_m[:, -1] - y_m[:, -2])
    return chord


def slopes_over_chords(height_m: np.ndarray, chord_m: np.ndarray,
                       config: HeightCostConfig = HeightCostConfig()) -> np.ndarray:
    """|C_h^k| (eq. 9) from sampled heights (m, H) and the chords of ``chord_lengths``; 0 where the
    vehicle stands (chord < min_chord_m)."""
    h = height_m
    dh = np.empty_like(h)
    dh[:, 1:-1] = h[:, 2:] - h[:, :-2]
    dh[:, 0], dh[:, -1] = h[:, 1] - h[:, 0], h[:, -1] - h[:, -2]
    np.abs(dh, out=dh)
    dh /= np.maximum(chord_m, config.min_chord_m)
    dh *= chord_m >= config.min_chord_m
    return dh


def _norm(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    return np.sqrt(dx * dx + dy * dy)  # np.hypot is ~20× slower and the overflow it guards against cannot occur


def height_cost(height_m: np.ndarray, x_m: np.ndarray, y_m: np.ndarray,
                config: HeightCostConfig = HeightCostConfig()) -> np.ndarray:
    """J_h of each candidate, (m,): the mean |slope| along it (dimensionless, rise over run)."""
    return point_slopes(height_m, x_m, y_m, config).mean(axis=1)


def height_cost_from_chords(height_m: np.ndarray, chord_m: np.ndarray,
                            config: HeightCostConfig = HeightCostConfig()) -> np.ndarray:
    """J_h (eq. 10) from sampled heights and precomputed chords, (m,)."""
    return slopes_over_chords(height_m, chord_m, config).mean(axis=1)
