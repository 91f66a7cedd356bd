"""The simulated human's decisions on their own channel, /ground_truth/human: the hidden weights in use,
the terrain class under the vehicle, the lane chosen and its probability. Ground truth for evaluation
(how well the weight learner recovers the hidden weights: lab/evaluation/human_identifiability.py);
dataset building and training never read this channel."""

from __future__ import annotations

HUMAN_TOPIC = "/ground_truth/human"
_NUM = {"type": "number"}
HUMAN_SCHEMA = {"title": "offroad.HumanDecision", "type": "object", "properties": {
    "stamp_ns": {"type": "integer"}, "terrain_class": {"type": "integer"},
    "weights": {"type": "array", "items": _NUM, "description": "hidden (w_h, w_r, w_Γ, w_s), sum 1"},
    "lane_m": _NUM, "blend_m": _NUM, "probability": _NUM, "speed_mps": _NUM}}


def write_decision(log, decision, log_ns: int) -> None:
    log.write_json(HUMAN_TOPIC, "offroad.HumanDecision", HUMAN_SCHEMA, {
        "stamp_ns": int(decision.stamp_ns), "terrain_class": int(decision.terrain_class),
        "weights": list(decision.weights), "lane_m": decision.lane_m, "blend_m": decision.blend_m,
        "probability": decision.probability, "speed_mps": decision.speed_mps}, log_ns)
