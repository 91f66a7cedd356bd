"""A weight frame from a plan: the planner's candidates of this step (planning/primitive_planner.py
PlanRecord) against the newest prediction — eq. 16 for every candidate, with their normalised costs."""

from __future__ import annotations

import numpy as np

from planning.weights.predicted_trajectory import PredictedTrajectory
from planning.weights.trajectory_distance import trajectory_distances
from planning.weights.weight_frame import WeightFrame


def plan_frame(record, prediction: PredictedTrajectory, candidate_set: str = "selectable",
               alignment: str = "arc_length", costs_of=None) -> WeightFrame:
    """The frame of one plan. ``candidate_set``: "selectable" — the candidates the plan chose among (finite
    f); "drivable" — those and the other drivable candidates the planner costed (PrimitivePlanner.learner_sample);
    "costed" — every candidate with four finite costs. ``alignment`` — which point of the prediction
    candidate point h (h = 1 … H) is compared with: "time" — the one at the same time (eq. 16 read
    literally); "arc_length" — the one as far along the predicted path as point h is along the
    candidate (the candidate's start point at the prediction's point at plan time). ValueError where the
    plan has no candidates or fewer than two are left (WeightFrame.build). ``costs_of``: None (the planner's
    costs), or a callable (record, xy (m, H + 1, 2) in the frame of the plan's start pose, the planner's costs
    (m, 4)) -> the costs the learner gets instead (an evaluation instrument: lab/evaluation/terrain_costs.py)."""
    if record.prepared is None or record.costs is None or record.total is None:
        raise ValueError("the plan record holds no candidates (no plan was made)")
    if candidate_set == "selectable":
        rows = np.flatnonzero(np.isfinite(record.total))
    elif candidate_set == "drivable":  # the selectable ones are drivable: the later filters only narrow
        drivable = record.drivable if record.drivable is not None else np.isfinite(record.total)
        rows = np.flatnonzero(drivable & np.all(np.isfinite(record.costs), axis=1))
    elif candidate_set == "costed":
        rows = np.flatnonzero(np.all(np.isfinite(record.costs), axis=1))
    else:
        raise ValueError(f"candidate_set must be 'selectable', 'drivable' or 'costed', got {candidate_set!r}")
    cands = record.prepared
    source = cands.rows[rows]
    xy = np.stack([cands.coordinates[0][source], cands.coordinates[1][source]], axis=2)  # (m, H + 1, 2), t = 0 first
    h = xy.shape[1] - 1
    costs = record.costs[rows] if costs_of is None else costs_of(record, xy, record.costs[rows])
    if alignment == "time":
        predicted = prediction.at(record.stamp_ns, np.arange(1, h + 1) * record.dt_s, record.start_pose)
        return WeightFrame.build(record.stamp_ns, costs, trajectory_distances(xy[:, 1:], predicted))
    if alignment != "arc_length":
        raise ValueError(f"alignment must be 'arc_length' or 'time', got {alignment!r}")
    s_pred, path = prediction.path_from(record.stamp_ns, record.start_pose)
    s_cand = np.cumsum(np.hypot(*np.moveaxis(np.diff(xy, axis=1), 2, 0)), axis=1)  # (m, H)
    at = np.stack([np.interp(s_cand, s_pred, path[:, 0]), np.interp(s_cand, s_pred, path[:, 1])], axis=2)
    return WeightFrame.build(record.stamp_ns, costs, trajectory_distances(xy[:, 1:], at))
