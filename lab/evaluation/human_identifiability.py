"""How much of the simulated human's hidden weights its driving reveals at all (beyond the paper; issue #7's
recovery target asks the weight learner for them).

A weight can only be learned from behaviour where it changes the behaviour. Here the question is put to
the human itself, with everything the learner lacks: each of its logged decisions (/ground_truth/human:
the lane and blend length it chose) is re-made on the true terrain — its own trajectory family
(sim_bridge/human/lane_paths.py), its own feelings of the four costs (terrain_feel.py) from the state it
decided on (the recorded ego state a reaction delay before the decision) — and then

- the **maximum-likelihood weights** of its Boltzmann choices (P(lane) ∝ exp(−w·J / T), T its known
  temperature, w ≥ 0 with Σw = 1): the best any learner could recover from what it did. A scenario whose
  ML weights are far from the hidden ones has weights its driving does not reveal;
- each weight's **influence**: the mean over decisions of w_j · std_P(J_j) / T under the hidden weights —
  how many nats that weight moves the choice by. Near 0 (e.g. roughness on smooth ground: every lane is
  as smooth as the next), no amount of driving shows it.

Evaluation only: it reads the ground-truth channel and regenerates the scenario from the collection's
terrain seed; nothing that learns calls it.
"""

from __future__ import annotations

import json
import shlex
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from sim_bridge.human.ground_truth import HUMAN_TOPIC


@dataclass(frozen=True)
class HumanChoices:
    """The decisions of one scenario: lane costs padded to the most lanes (+inf), the chosen lane, the
    hidden weights in use."""

    scenario: str
    costs: np.ndarray  # (n, L, 4) normalised (J_h, J_r, J_Γ, J_s) of every lane; padding +inf
    chosen: np.ndarray  # (n,) index of the lane taken
    hidden: np.ndarray  # (n, 4) hidden weights (sum 1) of each decision
    temperature: float
    unmatched: int = 0  # logged decisions whose lane is not in the re-made family, or whose costs are not finite

    def __len__(self) -> int:
        return len(self.chosen)


def choice_log_likelihood(w: np.ndarray, choices: HumanChoices) -> tuple[float, np.ndarray]:
    """(mean log P(chosen lane) under weights ``w`` (4,), its gradient): P = softmax(−w·J / T)."""
    j = np.where(np.isfinite(choices.costs), choices.costs, 0.0)
    valid = np.all(np.isfinite(choices.costs), axis=2)
    z = np.where(valid, -(j @ w) / choices.temperature, -np.inf)
    z -= z.max(axis=1, keepdims=True)
    p = np.exp(z)
    p /= p.sum(axis=1, keepdims=True)
    n = np.arange(len(choices))
    ll = float(np.mean(np.log(p[n, choices.chosen])))
    # ∂ log P_c / ∂w = −(J_c − Σ_k P_k J_k) / T
    grad = -np.mean(j[n, choices.chosen] - np.einsum("nl,nlj->nj", p, j), axis=0) / choices.temperature
    return ll, grad


def maximum_likelihood_weights(choices: HumanChoices) -> np.ndarray:
    """argmax over w ≥ 0, Σw = 1 of the mean log-likelihood — solved as a direction v ∈ [0, 1]⁴, w = v / Σv
    (as the weight learner: planning/weights/weight_solver.py), from the uniform start and from each
    vertex, the best kept."""
    if len(choices) == 0:
        raise ValueError(f"{choices.scenario}: no decisions to fit")

    def negative(v):
        total = float(v.sum())
        if total < 1e-9:
            return np.inf, np.zeros(4)
        u = v / total
        ll, g = choice_log_likelihood(u, choices)
        return -ll, -(g - float(g @ u)) / total

    starts = [np.full(4, 1.0), *np.eye(4) * 0.9 + 0.1]
    best = min((minimize(negative, s, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * 4) for s in starts),
               key=lambda r: r.fun)
    return best.x / best.x.sum()


def weight_influence(choices: HumanChoices) -> np.ndarray:
    """(4,) mean over decisions of w_j · std_P(J_j) / T, P the choice probabilities under the hidden weights."""
    valid = np.all(np.isfinite(choices.costs), axis=2)
    j = np.where(valid[..., None], choices.costs, 0.0)
    z = np.where(valid, -np.einsum("nlj,nj->nl", j, choices.hidden) / choices.temperature, -np.inf)
    p = np.exp(z - z.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    mean = np.einsum("nl,nlj->nj", p, j)
    std = np.sqrt(np.maximum(np.einsum("nl,nlj->nj", p, (j - mean[:, None, :]) ** 2), 0.0))
    return np.mean(std * choices.hidden, axis=0) / choices.temperature


def _flag(command: str, name: str) -> str | None:
    words = shlex.split(command)
    return words[words.index(name) + 1] if name in words[:-1] else None


def collection_configs(collection: Path) -> tuple[object, object]:
    """(SimConfig, HumanConfig) a collection was driven with: the files its collection.json names
    (``sim_config`` / ``human_config``, or the command's --config / --human), else the defaults."""
    from foundation.config import load_config
    from sim_bridge.human.human_config import HumanConfig
    from sim_bridge.sim_config import SimConfig

    index = json.loads((Path(collection) / "collection.json").read_text())
    sim_path = index.get("sim_config") or _flag(index.get("command", ""), "--config")
    human_path = index.get("human_config") or _flag(index.get("command", ""), "--human")
    sim = load_config(sim_path, SimConfig) if sim_path else SimConfig()
    human = load_config(human_path, HumanConfig) if human_path else HumanConfig()
    return sim, human


def run_choices(run: dict, sim, human) -> HumanChoices:
    """The decisions of one collection run (collection.json entry) re-made on its regenerated terrain."""
    from foundation.mcap.log_scan import scan_log
    from lab.replay.recorded_run import read_recorded_run
    from sim_bridge.human.human_driver import felt_lanes
    from sim_bridge.human.lane_paths import RouteFrame
    from sim_bridge.human.terrain_feel import TerrainFeel
    from sim_bridge.scenario_source import load_scenario

    scenario = load_scenario(run["scenario"], sim.terrain, run["terrain_seed"], None, None, None, None)
    feel, frame = TerrainFeel(scenario.heightmap), RouteFrame.of(scenario.route_xy_m)
    decisions = []
    for f in run["files"]:
        scan_log(f, lambda channel, message: decisions.append(json.loads(message.data)), topics=(HUMAN_TOPIC,))
    decisions.sort(key=lambda d: d["stamp_ns"])
    stacks = read_recorded_run(run["files"]).stacks
    stamps = np.array([s.stamp_ns for s in stacks])
    costs, chosen, hidden, unmatched = [], [], [], 0
    target = 0.0  # the speed target the decision planned with: the previous decision's (0 before the first)
    for d in decisions:
        at = d["stamp_ns"] - int(human.reaction_delay_s * 1e9)
        e = stacks[int(np.clip(np.searchsorted(stamps, at), 0, len(stacks) - 1))].ego
        paths, j = felt_lanes(frame, feel, human, float(e.position_m[0]), float(e.position_m[1]), float(e.yaw_rad),
                              float(np.hypot(*e.velocity_xy_mps)), target)
        target = d["speed_mps"]
        # the lane taken; its blend length is the nearest (near the goal the blends are cut to the distance
        # left, which the recorded state gives a little differently from the simulator's)
        lane = np.flatnonzero(np.isclose(paths.end_offset_m, d["lane_m"]))
        if not len(lane) or not np.all(np.isfinite(j)):
            unmatched += 1  # not of this family (another human config) or off the terrain
            continue
        costs.append(j)
        chosen.append(int(lane[np.argmin(np.abs(paths.blend_m[lane] - d["blend_m"]))]))
        hidden.append(d["weights"])
    width = max((len(c) for c in costs), default=0)
    padded = np.full((len(costs), width, 4), np.inf)
    for i, c in enumerate(costs):
        padded[i, :len(c)] = c
    return HumanChoices(run["scenario"], padded, np.asarray(chosen, dtype=int),
                        np.asarray(hidden, dtype=np.float64).reshape(-1, 4), human.temperature, unmatched)


def merge(parts: list[HumanChoices]) -> HumanChoices:
    """The decisions of several runs of one scenario as one set."""
    width = max(p.costs.shape[1] for p in parts)
    costs = np.concatenate([np.pad(p.costs, ((0, 0), (0, width - p.costs.shape[1]), (0, 0)),
                                   constant_values=np.inf) for p in parts])
    return HumanChoices(parts[0].scenario, costs, np.concatenate([p.chosen for p in parts]),
                        np.concatenate([p.hidden for p in parts]), parts[0].temperature, sum(p.unmatched for p in parts))


def identifiability(collection: Path) -> dict[str, dict]:
    """Per scenario of ``collection``: decisions, ML weights, their cosine to the mean hidden weights,
    argmax agreement, and each weight's influence."""
    sim, human = collection_configs(collection)
    per_scenario: dict[str, list[HumanChoices]] = {}
    for entry in json.loads((Path(collection) / "collection.json").read_text())["runs"]:
        per_scenario.setdefault(entry["scenario"], []).append(run_choices(entry, sim, human))
    out = {}
    for scenario, parts in per_scenario.items():
        choices = merge([p for p in parts if len(p)]) if any(len(p) for p in parts) else parts[0]
        if not len(choices):
            out[scenario] = {"decisions": 0}
            continue
        w = maximum_likelihood_weights(choices)
        hidden = choices.hidden.mean(axis=0)
        out[scenario] = {"decisions": len(choices), "unmatched": choices.unmatched, "ml_weights": w, "hidden": hidden,
                         "ml_cosine": float(w @ hidden / (np.linalg.norm(w) * np.linalg.norm(hidden))),
                         "ml_argmax_agrees": bool(np.argmax(w) == np.argmax(hidden)),
                         "influence": weight_influence(choices)}
    return out
