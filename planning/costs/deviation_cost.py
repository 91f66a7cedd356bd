"""Trajectory deviation cost J_Γ (paper §4.1 c, eqs. 12–13).

    J_Γ = Σ_{n=0}^{N_p} g(1 − n/N_p) · j_n / (N_p + 1)                 (12)
    j_n = w_d · d_n + w_θ · Δθ_n                                       (13)

g is the standard normal density, so the weight grows from g(1) = 0.242 at the start to
g(0) = 0.399 at the end: where a candidate leads matters more than where it starts (all start at
the ego). The N_p + 1 points are equidistant in arc length (equidistant.py). d_n (m) is the
distance to the route polyline in the map frame; Δθ_n (rad, in [0, π]) is the wrapped difference
between the candidate's heading and the direction of travel of the route's nearest segment
(route_lookup.py). The paper adds metres and radians with w_d = 0.8, w_θ = 0.2; so do we.
"""

from __future__ import annotations

import numpy as np

from planning.costs.cost_config import DeviationCostConfig
from planning.costs.equidistant import equidistant_points
from planning.costs.route_lookup import RouteLookup


def gaussian_weights(n_intervals: int) -> np.ndarray:
    """g(1 − n/N_p) for n = 0 … N_p: the standard normal density, (N_p + 1,)."""
    u = 1.0 - np.arange(n_intervals + 1) / n_intervals
    return np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi)


def wrap_abs(angle_rad: np.ndarray) -> np.ndarray:
    """|angle| wrapped into [0, π]."""
    return np.abs(angle_rad - (2.0 * np.pi) * np.rint(angle_rad / (2.0 * np.pi)))  # rint, not %: 20× faster


def deviation_cost(x_m: np.ndarray, y_m: np.ndarray, theta_rad: np.ndarray, route: RouteLookup,
                   config: DeviationCostConfig = DeviationCostConfig(),
                   steps_m: np.ndarray | None = None) -> np.ndarray:
    """J_Γ of each candidate, (m,). Candidate arrays (m, H ≥ 2) in the map frame; ``route``: the route's
    lookup for this map (``RouteLookup.build``); ``steps_m``: precomputed Δs (m, H − 1) or None."""
    x, y, th = (np.asarray(a, dtype=np.float64) for a in (x_m, y_m, theta_rad))
    if x.ndim != 2 or x.shape[1] < 2:
        raise ValueError(f"deviation cost needs (m, H ≥ 2) arrays, got {x.shape}")
    return deviation_cost_at(*equidistant_points(x, y, th, config.points, steps_m), route, config)


def deviation_cost_at(ex: np.ndarray, ey: np.ndarray, eth: np.ndarray, route,
                      config: DeviationCostConfig = DeviationCostConfig()) -> np.ndarray:
    """J_Γ (eqs. 12–13) from the N_p + 1 equidistant points (each (m, N_p + 1)); ``route``: anything with
    ``query(x, y) -> (distance_m, route_heading_rad)`` in the points' frame (RouteLookup, MapFrameRoute)."""
    n_p = ex.shape[1] - 1
    distance_m, route_heading = route.query(ex, ey)
    j = config.distance_weight * distance_m + config.heading_weight * wrap_abs(eth - route_heading)
    return j @ gaussian_weights(n_p) / (n_p + 1)
