"""All four costs of m candidates on one map stack: the (m, 4) matrix of §4.2–4.3, and f = w·J (eq. 15).

``cost_matrix(candidates, layers, route_map_xy, config) -> (m, 4)`` in the order (J_h, J_r, J_Γ, J_s),
normalised (NormalisationConfig: fixed physical scales by default). ``evaluate_costs`` returns the
same with what went into it (raw values, rejected rows, points off the map) for logging.

Candidates: any object with ``x_m, y_m, theta_rad, speed_mps, curvature_per_m`` arrays of one shape
(m, H ≥ 2), in the map frame (planning/clusters Candidates is one). Layers: a perception MapStack or a
CostLayers (anything with ``geometry``, ``elevation_m``, ``roughness_m2``).

Errors: a structural problem (shapes, a non-finite map layer, a bad route) raises CostInputError
before anything is computed. A candidate with a non-finite value is *rejected*: its row is +inf in
the normalised matrix (never selected, probability 0 under softmax(−f)) and counted in the report.
A point off the map reads the nearest edge value (map_sampling.py) and is counted per candidate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.grid_geometry import GridGeometry
from planning.costs.cost_config import CostConfig
from planning.costs.cost_errors import CostInputError
from planning.costs.deviation_cost import deviation_cost
from planning.costs.height_cost import height_cost
from planning.costs.map_sampling import BilinearSampler
from planning.costs.normalisation import normalise
from planning.costs.roughness_cost import roughness_cost
from planning.costs.route_lookup import RouteLookup
from planning.costs.smoothness_cost import smoothness_cost, step_lengths

COST_NAMES = ("height", "roughness", "deviation", "smoothness")
CANDIDATE_FIELDS = ("x_m", "y_m", "theta_rad", "speed_mps", "curvature_per_m")


@dataclass(frozen=True)
class CostLayers:
    """The two map layers the costs read, on their grid (rows = y, cols = x); a MapStack also fits."""

    geometry: GridGeometry
    elevation_m: np.ndarray  # M_h
    roughness_m2: np.ndarray  # M_r


@dataclass(frozen=True)
class CostReport:
    raw: np.ndarray  # (m, 4) J_h [-], J_r [m²], J_Γ [-], J_s [1/m]; rejected rows NaN
    costs: np.ndarray  # (m, 4) normalised; rejected rows +inf
    valid: np.ndarray  # (m,) bool: False = rejected (a non-finite candidate value)
    outside_points: np.ndarray  # (m,) int: points of each candidate off the map (clamped)
    route_fallback: bool  # the route missed the lookup extent: brute-force distances were used

    @property
    def rejected(self) -> int:
        return int(np.count_nonzero(~self.valid))


def evaluate_costs(candidates, layers, route_map_xy: np.ndarray, config: CostConfig = CostConfig()) -> CostReport:
    arrays = _candidate_arrays(candidates)
    x, y, theta, _, kappa = arrays
    m, _ = x.shape
    geometry = layers.geometry
    elevation, roughness = _layer(layers, "elevation_m"), _layer(layers, "roughness_m2")
    d = config.deviation
    margin = d.lookup_margin_m
    route = RouteLookup.build(route_map_xy, (geometry.x_min_m - margin, geometry.y_min_m - margin,
                                             geometry.x_max_m + margin, geometry.y_max_m + margin),
                              d.lookup_cell_m, d.refine_segments, d.route_step_m)
    valid = np.ones(m, dtype=bool)
    for a in arrays:
        valid &= np.isfinite(a).all(axis=1)
    raw = np.full((m, 4), np.nan)
    outside = np.zeros(m, dtype=np.int64)
    if valid.all():
        _fill(raw, outside, x, y, theta, kappa, geometry, elevation, roughness, route, config)
    elif valid.any():
        part_raw, part_out = np.full((int(valid.sum()), 4), np.nan), np.zeros(int(valid.sum()), dtype=np.int64)
        _fill(part_raw, part_out, x[valid], y[valid], theta[valid], kappa[valid], geometry, elevation, roughness,
              route, config)
        raw[valid], outside[valid] = part_raw, part_out
    return CostReport(raw, normalise(raw, valid, config.normalisation), valid, outside, route.fallback)


def cost_matrix(candidates, layers, route_map_xy: np.ndarray, config: CostConfig = CostConfig()) -> np.ndarray:
    """The normalised (m, 4) costs (J_h, J_r, J_Γ, J_s); rejected candidates' rows are +inf."""
    return evaluate_costs(candidates, layers, route_map_xy, config).costs


def total_cost(costs: np.ndarray, weights) -> np.ndarray:
    """f = w·J (eq. 15) with w/Σw, (m,). A row with any non-finite cost is +inf (never 0 · inf = NaN)."""
    c = np.asarray(costs, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] != 4:
        raise CostInputError(f"costs must be (m, 4), got {c.shape}")
    if w.shape != (4,) or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise CostInputError(f"weights must be 4 finite values ≥ 0 with a positive sum (w_h, w_r, w_Γ, w_s), got {w}")
    finite = np.all(np.isfinite(c), axis=1)
    return np.where(finite, np.where(finite[:, None], c, 0.0) @ (w / w.sum()), np.inf)


def _fill(raw, outside, x, y, theta, kappa, geometry, elevation, roughness, route, config) -> None:
    sampler = BilinearSampler(geometry, x, y)
    steps = step_lengths(x, y)
    raw[:, 0] = height_cost(sampler.sample(elevation), x, y, config.height)
    raw[:, 1] = roughness_cost(sampler.sample(roughness))
    raw[:, 2] = deviation_cost(x, y, theta, route, config.deviation, steps)
    raw[:, 3] = smoothness_cost(kappa, x, y, steps)
    outside[:] = sampler.outside.sum(axis=1)


def _candidate_arrays(candidates) -> tuple[np.ndarray, ...]:
    arrays = []
    for name in CANDIDATE_FIELDS:
        if not hasattr(candidates, name):
            raise CostInputError(f"candidates have no {name!r}; need {', '.join(CANDIDATE_FIELDS)}")
        arrays.append(np.asarray(getattr(candidates, name), dtype=np.float64))
    shape = arrays[0].shape
    if len(shape) != 2 or shape[1] < 2:
        raise CostInputError(f"candidate x_m must be (m, H ≥ 2), got {shape}")
    for name, a in zip(CANDIDATE_FIELDS, arrays):
        if a.shape != shape:
            raise CostInputError(f"candidate {name} has shape {a.shape}, x_m has {shape}")
    return tuple(arrays)


def _layer(layers, name: str) -> np.ndarray:
    if not hasattr(layers, name) or not hasattr(layers, "geometry"):
        raise CostInputError(f"map layers need 'geometry' and {name!r} (a MapStack or CostLayers)")
    a = np.asarray(getattr(layers, name))
    if a.shape != layers.geometry.shape:
        raise CostInputError(f"map layer {name} has shape {a.shape}, its grid is {layers.geometry.shape}")
    if not np.all(np.isfinite(a)):
        raise CostInputError(f"map layer {name} holds {int(np.count_nonzero(~np.isfinite(a)))} non-finite cells")
    return a
