"""What a plan chose and why (PlanRecord), and its record in the run log: /planning/plan (JSON, one
message per plan).

The record: the mode (primitives / stop / pivot), the start bin S_i, m, every candidate's four normalised
costs and f = w·J (eq. 15), the chosen one and the weights — what the weight learner weighs (eq. 16) and
the evaluation replays. The log message holds the chosen candidate's four costs (J_h, J_r, J_Γ, J_s) and
f, the weights, the reference distance the progress stage matched, how long the plan took and how old the
map stack was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PLAN = "/planning/plan"
_NUM = {"type": "number"}
PLAN_SCHEMA = {"title": "offroad.PlanRecord", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "mode": {"type": "string"}, "bin": {"type": "array", "items": {"type": "integer"}},
    "candidates": {"type": "integer"}, "costed": {"type": "integer"}, "chosen": {"type": "integer"},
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
        "candidates": int(record.candidates), "costed": int(record.costed), "chosen": int(chosen), "chosen_costs": [_num(c) for c in costs],
        "chosen_total": _num(total), "weights": [float(w) for w in record.weights],
        "reference_distance_m": _num(record.reference_distance_m), "plan_ms": float(plan_ms),
        "map_age_ms": _num(map_age_ms)}, now_ns)
