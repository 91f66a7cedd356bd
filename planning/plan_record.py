"""What a plan chose and why (PlanRecord), and its record in the run log: /planning/plan (JSON, one
message per plan).

The record: the mode (primitives / stop / pivot), the start bin S_i, m, every candidate's four normalised
costs and f = w·J (eq. 15), the chosen one and the weights — what the weight learner weighs (eq. 16) and
the evaluation replays. The log message holds the chosen candidate's four costs (J_h, J_r, J_Γ, J_s) and
f, the weights, the reference distance the progress stage matched, how long the plan took and how old the
map stack was.

With it, for Foxglove's 3D panel (foundation/mcap/foxglove_messages.py), both foxglove.SceneUpdate in frame
map and built on the log's writer thread where the log has one: /planning/plan_scene, the chosen candidate
as a green line strip (entity "plan"), and /planning/candidates, the costed candidates (at most
MAX_DRAWN_CANDIDATES, the lowest f first) as line strips coloured by their rank in f from green (lowest)
to red (highest), one entity "candidates" replaced by each plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

from foundation.mcap import foxglove_messages as fm
from foundation.mcap.vehicle_frames import MAP, write_proto_deferred

PLAN = "/planning/plan"
PLAN_SCENE = "/planning/plan_scene"
CANDIDATES = "/planning/candidates"
MAX_DRAWN_CANDIDATES = 120
PLAN_RGBA = (0.1, 0.9, 0.2, 1.0)
_NUM = {"type": "number"}
PLAN_SCHEMA = {"title": "offroad.PlanRecord", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "mode": {"type": "string"}, "bin": {"type": "array", "items": {"type": "integer"}},
    "candidates": {"type": "integer"}, "costed": {"type": "integer"}, "selectable": {"type": "integer"},
    "chosen": {"type": "integer"},
    "chosen_costs": {"type": "array", "items": _NUM}, "chosen_total": _NUM,
    "weights": {"type": "array", "items": _NUM}, "reference_distance_m": _NUM, "plan_ms": _NUM,
    "map_age_ms": _NUM}}


@dataclass
class PlanRecord:
    """What the last plan chose, for logging and the weight learner."""

    candidates: int = 0
    chosen: int = -1
    costs: np.ndarray | None = None  # (m, 4) normalised J; NaN rows: filtered out before costing
    total: np.ndarray | None = None  # (m,) f = w·J (+ the continuity cost), +inf where filtered out
    mode: str = ""
    bin: tuple[int, int] = (-1, -1)
    reference_distance_m: float = 0.0
    costed: int = 0  # candidates whose four costs were computed (the filters' survivors, or all)
    prepared: object = None  # the PreparedCandidates the rows index (map frame of the start pose; shared arrays)
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # world x, y, yaw of the candidates' start
    stamp_ns: int = 0  # the plan's time: every candidate's t = 0
    dt_s: float = 0.1  # the candidates' point spacing in time
    drivable: np.ndarray | None = None  # (m,) bool: drivable from the start state (start speed, roll limit); the
    # selectable ones are among them, and the weight learner may weigh the costed rest (learner_sample)
    weights: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # (w_h, w_r, w_Γ, w_s) the plan was made with


def _num(v) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def write_plan(log, record: PlanRecord, plan_ms: float, map_age_ms: float | None, now_ns: int) -> None:
    """One /planning/plan message from a PlanRecord."""
    chosen = record.chosen
    costs = record.costs[chosen].tolist() if record.costs is not None and chosen >= 0 else []
    total = record.total[chosen] if record.total is not None and chosen >= 0 else None
    log.write_json(PLAN, "offroad.PlanRecord", PLAN_SCHEMA, {
        "stamp_ns": int(now_ns), "mode": record.mode, "bin": [int(b) for b in record.bin],
        "candidates": int(record.candidates), "costed": int(record.costed),
        "selectable": int(np.count_nonzero(np.isfinite(record.total))) if record.total is not None else 0,
        "chosen": int(chosen), "chosen_costs": [_num(c) for c in costs],
        "chosen_total": _num(total), "weights": [float(w) for w in record.weights],
        "reference_distance_m": _num(record.reference_distance_m), "plan_ms": float(plan_ms),
        "map_age_ms": _num(map_age_ms)}, now_ns)
    write_plan_scenes(log, record, now_ns)


def _to_map(xy_start: np.ndarray, start_pose: tuple[float, float, float]) -> np.ndarray:
    """(..., 2) points in the candidates' frame (the start pose's) -> (..., 3) in frame map, z = 0."""
    x0, y0, yaw = start_pose
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = xy_start[..., 0], xy_start[..., 1]
    return np.stack([x0 + c * x - s * y, y0 + s * x + c * y, np.zeros_like(x)], axis=-1)


def plan_scene(coordinates: np.ndarray, row: int, start_pose, stamp_ns: int) -> SceneUpdate:
    xy = coordinates[:2, row].T  # (H, 2) x, y of the chosen row
    return fm.scene_update([fm.line_strip_entity("plan", _to_map(xy, start_pose), PLAN_RGBA, 0.25, MAP, stamp_ns)])


def candidates_scene(coordinates: np.ndarray, rows: np.ndarray, totals: np.ndarray, start_pose,
                     stamp_ns: int) -> SceneUpdate:
    points = _to_map(np.moveaxis(coordinates[:2, rows], 0, -1), start_pose)  # (n, H, 3)
    entity = fm.line_strips_entity("candidates", points, [(*rgb, 0.8) for rgb in fm.cost_colors(totals)], 0.05, MAP,
                                   stamp_ns, metadata={"drawn": len(rows)})
    return fm.scene_update([entity])


def write_plan_scenes(log, record: PlanRecord, now_ns: int) -> None:
    """/planning/plan_scene and /planning/candidates of a plan (nothing where it kept no candidates: a pivot
    or a stop in place). Hands the writer thread copies of the chosen rows and their costs (small) and the
    shared, never-changing candidate coordinates."""
    prepared = record.prepared
    if prepared is None or record.chosen < 0 or record.total is None:
        return
    coordinates, start, stamp = prepared.coordinates, tuple(record.start_pose), int(record.stamp_ns or now_ns)
    chosen_row = int(prepared.rows[record.chosen])
    write_proto_deferred(log, PLAN_SCENE, SceneUpdate, lambda: plan_scene(coordinates, chosen_row, start, stamp),
                         now_ns)
    total = np.asarray(record.total, dtype=np.float64)
    finite = np.flatnonzero(np.isfinite(total))
    drawn = finite[np.argsort(total[finite], kind="stable")[:MAX_DRAWN_CANDIDATES]]
    rows, totals = prepared.rows[drawn].copy(), total[drawn].copy()
    write_proto_deferred(log, CANDIDATES, SceneUpdate,
                         lambda: candidates_scene(coordinates, rows, totals, start, stamp), now_ns)
