"""The part of the four costs that depends only on the candidates' geometry, computed once per candidate set.

The map frame is the ego's footprint frame (perception/map_builder.py: origin at the ego, x along its
heading), and every behaviour cluster Γ(S_i) starts at that pose, so the candidates of a bin are the
same arrays in the map frame at every planning step — only the map layers and the route under them
change. Everything of eqs. 9–14 that reads geometry alone is therefore computed here once per bin:

- the bilinear sampling indices and weights of all m × H points on the grid (map_sampling.py);
- the chords |G_{k+1} − G_{k−1}| of eq. 9 (height_cost.py);
- J_s entirely (eq. 14 reads κ and Δs only);
- the N_p + 1 equidistant points of eq. 12 (equidistant.py), which the route is queried at;
- each candidate's length (the planner's progress filter reads it);
- the sampling points under the left track, the centre and the right track every 0.5 s, for the cross
  slope (the roll).

A planning step then samples two layers and queries the route: `evaluate_prepared` in cost_matrix.py.
A candidate with a non-finite value is kept as a row (so rows keep their indices) computed on zeros and
marked invalid; the cost matrix rejects it (+inf), as it does for raw candidates.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from perception.grid_geometry import GridGeometry
from planning.costs.cost_config import CostConfig, CostInputError
from planning.costs.deviation_in_time import time_indices
from planning.costs.equidistant import equidistant_points
from planning.costs.height_cost import chord_lengths
from planning.costs.map_sampling import BilinearSampler
from planning.costs.smoothness_cost import smoothness_cost, step_lengths

CANDIDATE_FIELDS = ("x_m", "y_m", "theta_rad", "speed_mps", "curvature_per_m")
SIDE_STEP = 5  # cross slope every 0.5 s of the 0.1 s candidates


FIELD_INDEX = {name: i for i, name in enumerate(CANDIDATE_FIELDS)}


@dataclass(frozen=True)
class PreparedCandidates:
    """m candidates with their geometry-only cost terms. The candidates are ``rows`` of ``coordinates``
    (the source set's (5, n, H) x, y, θ, v, κ, shared, never copied per step); read them with
    ``at_point`` / ``row`` (cheap) or the x_m … curvature_per_m properties (a copy)."""

    geometry: GridGeometry  # the grid the sampler was built for: layers must have it
    deviation_points: int  # N_p the equidistant points were built for
    coordinates: np.ndarray  # (5, n, H) map frame, invalid rows zeroed
    rows: np.ndarray  # (m,) rows of ``coordinates``
    valid: np.ndarray  # (m,) bool
    sampler: BilinearSampler
    chord_m: np.ndarray  # (m, H)
    smoothness_raw: np.ndarray  # (m,) J_s in 1/m
    equidistant_xy_theta: tuple[np.ndarray, np.ndarray, np.ndarray]  # each (m, N_p + 1)
    length_m: np.ndarray  # (m,) arc length of each candidate
    side_samplers: tuple[BilinearSampler, BilinearSampler, BilinearSampler]  # left track / centre / right track
    track_gauge_m: float  # distance between the two tracks (every SIDE_STEP-th point)

    def __len__(self) -> int:
        return len(self.rows)

    @classmethod
    def build(cls, candidates, geometry: GridGeometry, config: CostConfig = CostConfig(),
              track_gauge_m: float = 2.0) -> "PreparedCandidates":
        """``candidates``: anything with ``x_m, y_m, theta_rad, speed_mps, curvature_per_m`` of one shape
        (m, H ≥ 2) in the map frame; ``geometry``: the grid of the map stacks it will be costed on;
        ``track_gauge_m``: the vehicle's track gauge (where the cross slope is sampled)."""
        if not track_gauge_m > 0:
            raise CostInputError(f"track_gauge_m must be > 0, got {track_gauge_m}")
        arrays = candidate_arrays(candidates)
        valid = np.ones(arrays[0].shape[0], dtype=bool)
        for a in arrays:
            valid &= np.isfinite(a).all(axis=1)
        coordinates = np.stack(arrays)
        if not valid.all():
            coordinates[:, ~valid] = 0.0
        x, y, theta, _, kappa = coordinates
        steps = step_lengths(x, y)
        n_p = config.deviation.points
        sides = track_samplers(geometry, x[:, ::SIDE_STEP], y[:, ::SIDE_STEP], theta[:, ::SIDE_STEP], track_gauge_m)
        return cls(geometry, n_p, coordinates, np.arange(len(valid)), valid, BilinearSampler(geometry, x, y),
                   chord_lengths(x, y), smoothness_cost(kappa, x, y, steps),
                   equidistant_points(x, y, theta, n_p, steps), steps.sum(axis=1), sides, float(track_gauge_m))

    def take(self, rows) -> "PreparedCandidates":
        """A subset of the candidates (in the given order); the coordinates stay shared."""
        rows = np.asarray(rows, dtype=np.intp)
        return PreparedCandidates(
            self.geometry, self.deviation_points, self.coordinates, self.rows[rows], self.valid[rows],
            self.sampler.take_rows(rows), self.chord_m[rows], self.smoothness_raw[rows],
            tuple(a[rows] for a in self.equidistant_xy_theta), self.length_m[rows],
            tuple(side.take_rows(rows) for side in self.side_samplers), self.track_gauge_m)

    @property
    def nbytes(self) -> int:
        """Bytes of this set's own arrays (the shared ``coordinates`` counted once, here)."""
        arrays = [self.coordinates, self.rows, self.valid, self.chord_m, self.smoothness_raw, self.length_m,
                  *self.equidistant_xy_theta]
        return sum(a.nbytes for a in arrays) + sum(s.nbytes for s in (self.sampler, *self.side_samplers))

    def cross_slopes(self, elevation_m: np.ndarray) -> np.ndarray:
        """(m, points) the tangent of the roll at every SIDE_STEP-th point of each candidate
        (``side_points``): the steeper of the two half-gauge slopes |M_h(left track) − M_h(centre)| and
        |M_h(centre) − M_h(right track)| over gauge / 2. J_h (eq. 9) differentiates along the path only, so a path along a side slope costs
        nothing there — this is what keeps it off embankments. Half gauges, not the whole: with one track
        on an embankment's crest and the other down its flank the vehicle tips about the crest, at the
        flank's slope, while the two tracks' heights differ by less (long_curve: the track-to-track slope
        read 12–14° where the INS measured 20–25° of roll)."""
        return half_gauge_cross_slope(elevation_m, self.side_samplers, self.track_gauge_m)

    @property
    def side_points(self) -> np.ndarray:
        """The point indices the side samplers (and ``cross_slopes``) read: every SIDE_STEP-th."""
        return np.arange(0, self.coordinates.shape[2], SIDE_STEP)

    def at_point(self, field: str, point: int) -> np.ndarray:
        """One field (``x_m`` … ``curvature_per_m``) of every candidate at one point index, (m,)."""
        return self.coordinates[FIELD_INDEX[field]][self.rows, point]

    def at_points(self, field: str, points: np.ndarray) -> np.ndarray:
        """One field of every candidate at the point indices ``points``, (m, len(points))."""
        return self.coordinates[FIELD_INDEX[field]][np.ix_(self.rows, points)]

    @cached_property
    def timed_xy_theta(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(indices, x, y, θ) at the N_p + 1 equally spaced times of J_Γ in time (deviation_in_time.py), each
        (m, N_p + 1): geometry only, so computed on first use and kept (a bin's set is costed every plan)."""
        idx = time_indices(self.coordinates.shape[2], self.deviation_points)
        return (idx, *(self.at_points(f, idx) for f in ("x_m", "y_m", "theta_rad")))

    def row(self, k: int) -> np.ndarray:
        """Candidate k's (5, H) x, y, θ, v, κ."""
        return self.coordinates[:, self.rows[k]]

    def _field(self, name: str) -> np.ndarray:
        return self.coordinates[FIELD_INDEX[name]][self.rows]

    x_m = property(lambda self: self._field("x_m"))
    y_m = property(lambda self: self._field("y_m"))
    theta_rad = property(lambda self: self._field("theta_rad"))
    speed_mps = property(lambda self: self._field("speed_mps"))
    curvature_per_m = property(lambda self: self._field("curvature_per_m"))


def track_samplers(geometry: GridGeometry, x_m: np.ndarray, y_m: np.ndarray, theta_rad: np.ndarray,
                   track_gauge_m: float) -> tuple[BilinearSampler, BilinearSampler, BilinearSampler]:
    """Samplers under the left track, the centre and the right track of a vehicle at (x, y) facing θ (arrays
    of one shape, map frame): half the gauge along the left normal, none, half along the right one."""
    half = 0.5 * track_gauge_m
    nx, ny = -np.sin(theta_rad) * half, np.cos(theta_rad) * half  # left normal × half the gauge
    return (BilinearSampler(geometry, x_m + nx, y_m + ny), BilinearSampler(geometry, x_m, y_m),
            BilinearSampler(geometry, x_m - nx, y_m - ny))


def half_gauge_cross_slope(elevation_m: np.ndarray, samplers, track_gauge_m: float) -> np.ndarray:
    """The tangent of the roll at each sampled pose (``track_samplers``' shape): the steeper of the two
    half-gauge slopes |M_h(left) − M_h(centre)| and |M_h(centre) − M_h(right)| over gauge / 2."""
    left, centre, right = (side.sample(elevation_m) for side in samplers)
    return np.maximum(np.abs(left - centre), np.abs(centre - right)) / (0.5 * track_gauge_m)


def candidate_arrays(candidates) -> tuple[np.ndarray, ...]:
    """The five candidate arrays as float64, checked for names and one (m, H ≥ 2) shape."""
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
