"""What the simulated human feels about a path, on the TRUE terrain (its privileged knowledge).

The four notions of paper §4.1 — height change, roughness, deviation from the route, smoothness —
measured on the simulator's heightmap instead of the LiDAR maps, so the hidden weights have the
meaning the weight learner gives its own (lab/evaluation/human_identifiability.py compares the two):

- height: mean |Δz / Δs| along the path (the magnitude of eq. 9's slope), z the true surface;
- roughness: mean variance of z within the 0.5 m cell around each point (the map's M_r resolution),
  from the heightmap at its own 0.2 m cells;
- deviation: Σ g(1 − n/N)·(0.8·|d_n| + 0.2·|Δθ_n|)/(N + 1) at the points (eqs. 12–13's weighting), d the
  Frenet offset;
- smoothness: ∫ κ² ds as Σ κ_n² Δs_n (eq. 14), κ_n the turn between steps over Δs_n (the path's geometry).

Each divided by the same physical scale as the planner's (0.3, 0.01 m², 0.4, 0.1 /m:
planning/costs/cost_config.py) so "one unit" means the same to both.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

SCALES = np.array([0.3, 0.01, 0.4, 0.1])  # J_h, J_r m², J_Γ, J_s 1/m — NormalisationConfig's defaults
ROUGHNESS_WINDOW_M = 0.5


class TerrainFeel:
    def __init__(self, heightmap):
        self.heightmap = heightmap
        h = np.asarray(heightmap.heights_m, dtype=np.float64)
        k = max(1, int(round(ROUGHNESS_WINDOW_M / heightmap.cell_m)))
        mean = ndimage.uniform_filter(h, size=k, mode="nearest")
        mean_sq = ndimage.uniform_filter(h * h, size=k, mode="nearest")
        self.variance_m2 = np.maximum(mean_sq - mean * mean, 0.0)  # per heightmap sample, window k × k

    def variance_at(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        hm = self.heightmap
        i = np.clip(np.rint((np.asarray(x_m) - hm.origin_x_m) / hm.cell_m).astype(int), 0, hm.shape[1] - 1)
        j = np.clip(np.rint((np.asarray(y_m) - hm.origin_y_m) / hm.cell_m).astype(int), 0, hm.shape[0] - 1)
        return self.variance_m2[j, i]

    def costs(self, xy: np.ndarray, offset_m: np.ndarray, route_heading_rad: np.ndarray,
              start_xy: np.ndarray) -> np.ndarray:
        """(n, 4) normalised (J_h, J_r, J_Γ, J_s) of n paths of H points ``xy`` (n, H, 2) that start at
        ``start_xy``; ``offset_m`` (n, H) their Frenet offsets, ``route_heading_rad`` (n, H) the route's
        direction beside each point."""
        pts = np.concatenate([np.broadcast_to(np.asarray(start_xy, float), (xy.shape[0], 1, 2)), xy], axis=1)
        z = np.nan_to_num(self.heightmap.height_at(pts[..., 0], pts[..., 1]), nan=0.0)
        step = np.diff(pts, axis=1)
        ds = np.hypot(step[..., 0], step[..., 1])
        moving = ds > 1e-3
        slope = np.where(moving, np.abs(np.diff(z, axis=1)) / np.maximum(ds, 1e-3), 0.0)
        j_h = slope.mean(axis=1)
        j_r = self.variance_at(xy[..., 0], xy[..., 1]).mean(axis=1)
        heading = np.arctan2(step[..., 1], step[..., 0])
        dtheta = np.abs(np.angle(np.exp(1j * (heading - route_heading_rad))))
        n = xy.shape[1]
        g = np.exp(-0.5 * (1.0 - np.arange(n) / max(n - 1, 1)) ** 2) / np.sqrt(2 * np.pi)
        j_d = (0.8 * np.abs(offset_m) + 0.2 * np.where(moving, dtheta, 0.0)) @ g / n
        turn = np.abs(np.angle(np.exp(1j * np.diff(heading, axis=1))))
        kappa = np.where(moving[:, 1:], turn / np.maximum(ds[:, 1:], 1e-3), 0.0)
        j_s = np.sum(kappa * kappa * ds[:, 1:], axis=1)
        return np.column_stack([j_h, j_r, j_d, j_s]) / SCALES
