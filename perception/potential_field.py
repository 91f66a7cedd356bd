"""The artificial potential field map M_f (paper §3.1 c, eqs. 3–5).

U = U_att + U_rep (eq. 3) at every cell centre p_i:
  U_att = ½ θ d²                      for d = d(p_i, p_goal) ≤ d*   (eq. 4)
          θ d* d − ½ θ (d*)²          for d > d*
  U_rep = ½ η (1/D − 1/D*)²           for D = D(p_i, p_obs) ≤ D*    (eq. 5)
          0                           for D > D*
p_goal is the guide point, D the distance to the nearest obstacle cell centre (an exact Euclidean
distance transform of M_o, scipy.ndimage). Inside an obstacle cell D = 0 would make U_rep infinite;
we take D = cell/2, the distance to the cell's own edge, so the peak is finite and the same for
every obstacle.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from perception.map_config import PotentialFieldConfig


def attractive_potential(distance_m: np.ndarray, cfg: PotentialFieldConfig) -> np.ndarray:
    """Eq. 4: quadratic up to d*, conic (linear, continuous in value and slope) beyond."""
    d, ds, th = np.asarray(distance_m, dtype=np.float64), cfg.attractive_switch_m, cfg.theta
    return np.where(d <= ds, 0.5 * th * d * d, th * ds * d - 0.5 * th * ds * ds)


def repulsive_potential(distance_m: np.ndarray, cfg: PotentialFieldConfig) -> np.ndarray:
    """Eq. 5 for distances already floored above zero."""
    d, d_star = np.asarray(distance_m, dtype=np.float64), cfg.repulsive_range_m
    with np.errstate(divide="ignore"):
        u = 0.5 * cfg.eta * (1.0 / d - 1.0 / d_star) ** 2
    return np.where(d <= d_star, u, 0.0)


def obstacle_distance(obstacles: np.ndarray, cell_m: float) -> np.ndarray:
    """Distance (m) from every cell centre to the nearest obstacle cell centre; +inf with no obstacle."""
    if not obstacles.any():
        return np.full(obstacles.shape, np.inf)
    return ndimage.distance_transform_edt(obstacles == 0, sampling=cell_m)


def potential_field(centres_xy: tuple[np.ndarray, np.ndarray], goal_xy: np.ndarray, obstacles: np.ndarray,
                    cell_m: float, cfg: PotentialFieldConfig) -> np.ndarray:
    """M_f (eq. 3) on the cell centres ``centres_xy`` (each ny × nx)."""
    x, y = centres_xy
    u_att = attractive_potential(np.hypot(x - goal_xy[0], y - goal_xy[1]), cfg)
    d_obs = np.maximum(obstacle_distance(obstacles, cell_m), 0.5 * cell_m)
    return u_att + repulsive_potential(d_obs, cfg)
