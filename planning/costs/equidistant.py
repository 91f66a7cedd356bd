"""Resample each candidate at N_p + 1 points equidistant in arc length (eq. 12's "equidistant points").

n = 0 … N_p at s_n = n/N_p · L, L the candidate's length (linear interpolation between its samples,
heading included: the candidates' headings are continuous, unwrapped, as the primitives store them).
A candidate that does not move (L < 1 µm, a stop at standstill) has all N_p + 1 points at its start.
Vectorised over the candidates: each row's normalised arc length s/L ∈ [0, 1] is offset by 2·row, so
one ``searchsorted`` over the flattened rows finds every bracket at once.
"""

from __future__ import annotations

import numpy as np

from planning.costs.smoothness_cost import step_lengths

MIN_LENGTH_M = 1e-6


def equidistant_points(x_m: np.ndarray, y_m: np.ndarray, theta_rad: np.ndarray, n_intervals: int,
                       steps_m: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, θ) at N_p + 1 equidistant points, each (m, N_p + 1). ``steps_m``: Δs (m, H − 1) or None."""
    m, h = x_m.shape
    ds = step_lengths(x_m, y_m) if steps_m is None else steps_m
    s = np.zeros((m, h))
    np.cumsum(ds, axis=1, out=s[:, 1:])
    length = s[:, -1:]
    still = length[:, 0] < MIN_LENGTH_M
    frac = s / np.where(still[:, None], 1.0, length)
    frac[still] = 0.0
    offset = 2.0 * np.arange(m)[:, None]
    flat = (frac + offset).ravel()
    targets = (np.linspace(0.0, 1.0, n_intervals + 1)[None, :] + offset).ravel()
    row_start = np.repeat(np.arange(m) * h, n_intervals + 1)
    k = np.clip(np.searchsorted(flat, targets, side="right") - 1, row_start, row_start + h - 2)
    span = flat[k + 1] - flat[k]
    # span = 0: two samples at one place (a stop); either end of the bracket is the same point.
    w = np.clip((targets - flat[k]) / np.maximum(span, 1e-300), 0.0, 1.0)
    out = []
    for a in (x_m, y_m, theta_rad):
        f = a.ravel()
        out.append((f[k] + w * (f[k + 1] - f[k])).reshape(m, n_intervals + 1))
    return out[0], out[1], out[2]
