"""Hand-built straight candidates and the stage context the selection stages read them through, whose lengths,
speeds and end points can be worked out on paper. Used by tests/planning/test_candidate_stages.py (each
selection stage on its own) and tests/planning/test_hard_filters.py (the hard filters of selection = "costs"),
which judge the same candidates against the same context."""

from __future__ import annotations

import numpy as np

from planning.candidate_stages import StageContext
from planning.costs.prepared_candidates import PreparedCandidates
from tests.costs.conftest import Batch, grid

DT = 0.1


def straight_profile(speeds: np.ndarray, y_m: float = 0.0) -> Batch:
    """One straight candidate along +x at y = y_m with speed profile ``speeds`` (point 0 at t = 0, x = 0)."""
    v = np.asarray(speeds, dtype=np.float64)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * DT)])
    full = np.ones((1, len(v)))
    return Batch(x[None], y_m * full, 0.0 * full, v[None], 0.0 * full)


def constant_speed(speed: float, y_m: float = 0.0, points: int = 61) -> Batch:
    return straight_profile(np.full(points, speed), y_m)


def stage_context(batch: Batch, *, start_speed=4.0, reference=24.0, stopping=False, in_reach=False, goal_x=100.0,
                  end_offset=None, corridor_m=3.0, elevation=None, roll_rad=0.0,
                  measured_heading_rad=0.0) -> StageContext:
    g = grid()
    c = PreparedCandidates.build(batch, g)
    offsets = np.abs(c.at_point("y_m", -1)) if end_offset is None else np.asarray(end_offset, dtype=np.float64)
    return StageContext(c, start_speed, np.zeros(g.shape) if elevation is None else elevation, np.tan(np.deg2rad(15.0)),
                        reference, stopping, in_reach, np.array([goal_x, 0.0]), np.array([1.0, 0.0]), offsets,
                        corridor_m, roll_rad=roll_rad, measured_heading_rad=measured_heading_rad)


def all_alive(n: int) -> np.ndarray:
    return np.ones(n, dtype=bool)
