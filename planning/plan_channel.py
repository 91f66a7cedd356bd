"""The planner's record in the run log: /planning/plan (JSON, one message per plan).

What the primitive planner chose and why: the mode (primitives / stop), the start bin S_i, m, the
chosen candidate's four normalised costs (J_h, J_r, J_Γ, J_s) and f = w·J (eq. 15), the weights, the
reference distance the progress filter matched, how long the plan took and how old the map stack was.
"""

from __future__ import annotations

import math

import numpy as np

PLAN = "/planning/plan"
_NUM = {"type": "number"}
PLAN_SCHEMA = {"title": "offroad.PlanRecord", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "mode": {"type": "string"}, "bin": {"type": "array", "items": {"type": "integer"}},
    "candidates": {"type": "integer"}, "costed": {"type": "integer"}, "chosen": {"type": "integer"},
    "chosen_costs": {"type": "array", "items": _NUM}, "chosen_total": _NUM,
    "weights": {"type": "array", "items": _NUM}, "reference_distance_m": _NUM, "plan_ms": _NUM,
    "map_age_ms": _NUM}}


def _num(v) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def write_plan(log, record, weights, plan_ms: float, map_age_ms: float | None, now_ns: int) -> None:
    """One /planning/plan message from a PlanRecord (planning/primitive_planner.py)."""
    chosen = record.chosen
    costs = record.costs[chosen].tolist() if record.costs is not None and chosen >= 0 else []
    total = record.total[chosen] if record.total is not None and chosen >= 0 else None
    log.write_json(PLAN, "offroad.PlanRecord", PLAN_SCHEMA, {
        "stamp_ns": int(now_ns), "mode": record.mode, "bin": [int(b) for b in record.bin],
        "candidates": int(record.candidates), "costed": int(record.costed), "chosen": int(chosen), "chosen_costs": [_num(c) for c in costs],
        "chosen_total": _num(total), "weights": [float(w) for w in np.asarray(weights)],
        "reference_distance_m": _num(record.reference_distance_m), "plan_ms": float(plan_ms),
        "map_age_ms": _num(map_age_ms)}, now_ns)
