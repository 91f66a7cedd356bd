"""The weight learner's and the predictor's records in the run log (JSON, one message each).

/planning/weights: every solve — ok or refused (and why), the weights w/Σw the planner uses (the low-pass
of the solutions, weight_low_pass.py) and the window's own solution (null where refused), Σw (the
softmax's inverse temperature), eq. 18's expected distance at start and end (metres, / N), the objective
minimised (WeightConfig.objective) and its value at start and end (metres or nats), iterations, solve time,
frames and candidates. /planning/prediction: each prediction of the network in the world frame with
its time axis, and how long the tick took; with it, for Foxglove's 3D panel, /planning/prediction_scene: the
predicted path as a magenta line strip in frame map (foxglove.SceneUpdate, entity "prediction").
"""

from __future__ import annotations

import math

import numpy as np

from foundation.mcap import foxglove_messages as fm
from foundation.mcap.vehicle_frames import MAP

WEIGHTS = "/planning/weights"
PREDICTION = "/planning/prediction"
PREDICTION_SCENE = "/planning/prediction_scene"
_NUM = {"type": "number"}
_NUMS = {"type": "array", "items": _NUM}
WEIGHTS_SCHEMA = {"title": "offroad.WeightSolution", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "ok": {"type": "boolean"}, "weights": _NUMS,
    "solved_weights": {"type": ["array", "null"], "items": _NUM}, "scale": _NUM, "loss_m": _NUM,
    "start_loss_m": _NUM, "objective": {"type": "string"}, "objective_value": _NUM, "start_objective_value": _NUM,
    "iterations": {"type": "integer"}, "evaluations": {"type": "integer"}, "solve_ms": _NUM,
    "frames": {"type": "integer"}, "candidates": {"type": "integer"}, "reason": {"type": "string"}}}
PREDICTION_SCHEMA = {"title": "offroad.Prediction", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "t_s": _NUMS, "x_m": _NUMS, "y_m": _NUMS, "predict_ms": _NUM}}


def _num(v) -> float | None:
    return float(v) if v is not None and math.isfinite(float(v)) else None


def write_weights(log, sol, now_ns: int) -> None:
    log.write_json(WEIGHTS, "offroad.WeightSolution", WEIGHTS_SCHEMA, {
        "stamp_ns": int(sol.stamp_ns), "ok": bool(sol.ok), "weights": [float(w) for w in sol.weights],
        "solved_weights": None if sol.solved_weights is None else [float(w) for w in sol.solved_weights],
        "scale": _num(sol.scale), "loss_m": _num(sol.loss_m), "start_loss_m": _num(sol.start_loss_m),
        "objective": sol.objective, "objective_value": _num(sol.objective_value),
        "start_objective_value": _num(sol.start_objective_value), "iterations": int(sol.iterations),
        "evaluations": int(sol.evaluations), "solve_ms": float(sol.solve_ms),
        "frames": int(sol.frames), "candidates": int(sol.candidates), "reason": sol.reason}, now_ns)


def write_prediction(log, prediction, predict_ms: float, now_ns: int) -> None:
    log.write_json(PREDICTION, "offroad.Prediction", PREDICTION_SCHEMA, {
        "stamp_ns": int(prediction.stamp_ns), "t_s": prediction.t_s.tolist(), "x_m": prediction.xy_m[:, 0].tolist(),
        "y_m": prediction.xy_m[:, 1].tolist(), "predict_ms": float(predict_ms)}, now_ns)
    xy = np.asarray(prediction.xy_m, dtype=np.float64)
    log.write_proto(PREDICTION_SCENE, fm.scene_update([fm.line_strip_entity(
        "prediction", np.column_stack([xy, np.zeros(len(xy))]), (0.9, 0.2, 0.9, 1.0), 0.2, MAP,
        int(prediction.stamp_ns))]), now_ns)
