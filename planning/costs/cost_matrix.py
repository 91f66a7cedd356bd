"""All four costs of m candidates on one map stack: the (m, 4) matrix of §4.2–4.3, and f = w·J (eq. 15).

``cost_matrix(candidates, layers, route_map_xy, config) -> (m, 4)`` in the order (J_h, J_r, J_Γ, J_s),
normalised (NormalisationConfig: fixed physical scales by default). ``evaluate_costs`` returns the
same with what went into it (raw values, rejected rows, points off the map) for logging.

Candidates: any object with ``x_m, y_m, theta_rad, speed_mps, curvature_per_m`` arrays of one shape
(m, H ≥ 2), in the map frame (planning/clusters Candidates is one). Layers: a perception MapStack or a
CostLayers (anything with ``geometry``, ``elevation_m``, ``roughness_m2``).

Per call, everything that depends on the candidates' geometry alone is computed first
(prepared_candidates.py); a caller whose candidates repeat (the planner: a bin's segments are the same
arrays in the map frame every step) passes PreparedCandidates and a prepared route lookup
(route_window.py) and pays only for the layer samples and the route query.

Errors: a structural problem (shapes, a non-finite map layer, a bad route) raises CostInputError
before anything is computed. A candidate with a non-finite value is *rejected*: its row is +inf in
the normalised matrix (never selected, probability 0 under softmax(−f)) and counted in the report.
A point off the map reads the nearest edge value (map_sampling.py) and is counted per candidate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.grid_geometry import GridGeometry
from planning.costs.cost_config import CostConfig, CostInputError
from planning.costs.deviation_cost import deviation_cost_at
from planning.costs.deviation_in_time import TimedReference, deviation_in_time_at
from planning.costs.height_cost import height_cost_from_chords
from planning.costs.normalisation import normalise
from planning.costs.prepared_candidates import PreparedCandidates
from planning.costs.roughness_cost import roughness_cost
from planning.costs.route_lookup import RouteLookup

COST_NAMES = ("height", "roughness", "deviation", "smoothness")


@dataclass(frozen=True)
class CostLayers:
    """The two map layers the costs read, on their grid (rows = y, cols = x); a MapStack also fits."""

    geometry: GridGeometry
    elevation_m: np.ndarray  # M_h
    roughness_m2: np.ndarray  # M_r
    built_at: tuple[float, float, float] | None = None  # world (x, y, yaw) of the ego frame they are in (None: now)
    obstacle: np.ndarray | None = None  # M_o (0 / 1) where known: the hard filters keep candidates off it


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


def evaluate_costs(candidates, layers, route, config: CostConfig = CostConfig(),
                   reference: TimedReference | None = None) -> CostReport:
    """``candidates``: raw candidate arrays or a PreparedCandidates for the layers' grid; ``route``: the
    route polyline (M × 2) in the map frame, or a prepared lookup with ``query`` (route_window.py);
    ``reference``: the timed reference — J_Γ then in time (deviation_in_time.py), the route unused."""
    geometry = layers.geometry
    elevation, roughness = checked_layers(layers)
    if isinstance(candidates, PreparedCandidates):
        prepared = candidates
        if prepared.geometry != geometry or prepared.deviation_points != config.deviation.points:
            raise CostInputError(f"candidates were prepared for grid {prepared.geometry} and N_p = "
                                 f"{prepared.deviation_points}, the layers are on {geometry} with N_p = "
                                 f"{config.deviation.points}")
    else:
        prepared = PreparedCandidates.build(candidates, geometry, config)
    lookup = None if reference is not None else _route_lookup(route, geometry, config)
    return evaluate_prepared(prepared, elevation, roughness, lookup, config, reference)


def evaluate_prepared(prepared: PreparedCandidates, elevation_m: np.ndarray, roughness_m2: np.ndarray, route,
                      config: CostConfig = CostConfig(), reference: TimedReference | None = None) -> CostReport:
    """The costs of prepared candidates on two checked layers and a route lookup: per step only the layer
    samples (J_h, J_r) and the route query (J_Γ) are computed; J_s and the geometry come prepared. With a
    timed ``reference``, J_Γ is measured against it at the same time steps (``route`` unused)."""
    sampler = prepared.sampler
    raw = np.empty((len(prepared), 4))
    raw[:, 0] = height_cost_from_chords(sampler.sample(elevation_m), prepared.chord_m, config.height)
    raw[:, 1] = roughness_cost(sampler.sample(roughness_m2))
    if reference is None:
        raw[:, 2] = deviation_cost_at(*prepared.equidistant_xy_theta, route, config.deviation)
    else:
        h = prepared.coordinates.shape[2]
        if len(reference.x_m) != h:
            raise CostInputError(f"a timed reference of {len(reference.x_m)} points for candidates of {h}")
        idx, ex, ey, eth = prepared.timed_xy_theta
        raw[:, 2] = deviation_in_time_at(ex, ey, eth, reference, idx, config.deviation)
    raw[:, 3] = prepared.smoothness_raw
    valid = prepared.valid
    raw[~valid] = np.nan
    outside = np.where(valid, sampler.outside.sum(axis=1), 0)
    fallback = bool(route.fallback) if route is not None else False
    return CostReport(raw, normalise(raw, valid, config.normalisation), valid, outside, fallback)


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


def _route_lookup(route, geometry: GridGeometry, config: CostConfig):
    if hasattr(route, "query"):
        return route
    d = config.deviation
    margin = d.lookup_margin_m
    return RouteLookup.build(route, (geometry.x_min_m - margin, geometry.y_min_m - margin,
                                     geometry.x_max_m + margin, geometry.y_max_m + margin),
                             d.lookup_cell_m, d.refine_segments, d.route_step_m)


def checked_layers(layers) -> tuple[np.ndarray, np.ndarray]:
    """(M_h, M_r) of a MapStack or CostLayers, each checked for its grid's shape and finite cells
    (CostInputError naming the layer otherwise)."""
    return _layer(layers, "elevation_m"), _layer(layers, "roughness_m2")


def _layer(layers, name: str) -> np.ndarray:
    if not hasattr(layers, name) or not hasattr(layers, "geometry"):
        raise CostInputError(f"map layers need 'geometry' and {name!r} (a MapStack or CostLayers)")
    a = np.asarray(getattr(layers, name))
    if a.shape != layers.geometry.shape:
        raise CostInputError(f"map layer {name} has shape {a.shape}, its grid is {layers.geometry.shape}")
    if not np.all(np.isfinite(a)):
        raise CostInputError(f"map layer {name} holds {int(np.count_nonzero(~np.isfinite(a)))} non-finite cells")
    return a
