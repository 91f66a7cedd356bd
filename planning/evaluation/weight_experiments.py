"""The paper's weight experiments (§5.3) and the recovery of the simulated human's weights, from the
adaptive replays of a MANNED collection (planning/evaluation/replay_cache.py).

- ``learned_weights``: per scenario, the mean of the weights the adaptive planner planned with once the
  learner had solved (the paper's Table of optimal human-like weights), beside the paper's row.
- ``recovery`` (beyond the paper): those against the human's hidden weights over the same frames — the
  cosine similarity of the mean weights, whether the largest is the same, and the median per-frame
  cosine.
- ``selection`` (paper §5.3.4): per frame, the scenario's key metric of the candidate the adaptive
  weights chose against those the fixed rows of the *other* scenarios chose on the same candidates:
  optimal (strictly best), joint optimal (tied best: the same candidate), non-optimal. Key metric
  (DESIGN §7): ramp / undulate — height variation (J_h, mean |slope|); rough / cross — roughness (J_r,
  m²); base / long_curve — mean deviation from the route (metres).
- ``candidates``: one frame per scenario (the middle of its predicted frames): the candidates each
  planner chose, their four costs and their totals under every scenario's weights (the paper's
  candidate-cost tables).
"""

from __future__ import annotations

import numpy as np

from planning.costs.cost_config import NormalisationConfig
from planning.paper_weights import PAPER_WEIGHTS

SCENARIOS = tuple(PAPER_WEIGHTS)
COST_NAMES = ("w_h", "w_r", "w_Γ", "w_s")
KEY_METRIC = {"ramp": "height", "undulate": "height", "rough": "roughness", "cross": "roughness",
              "base": "deviation", "long_curve": "deviation"}
TIE_TOLERANCE = 1e-9


def _rows(w) -> np.ndarray:
    w = np.asarray(w, dtype=np.float64)
    return w / w.sum(axis=-1, keepdims=True)


def fixed_choice(run, k: int, weights) -> int:
    """The candidate of frame k that fixed ``weights`` choose: argmin(J @ w/Σw + offset) (replay_cache.py)."""
    s = run.frame(k)
    return int(np.argmin(run.costs[s] @ _rows(weights) + run.offsets[s]))


def key_metric(run, k: int, candidate: int, metric: str) -> float:
    s = run.frame(k)
    scales = NormalisationConfig().scales
    if metric == "height":
        return float(run.costs[s][candidate, 0] * scales[0])
    if metric == "roughness":
        return float(run.costs[s][candidate, 1] * scales[1])
    return float(run.route_offset_m[s][candidate])


def _evaluated_frames(run) -> np.ndarray:
    """Frames the learner's weights drove: planned, with a prediction, after the first good solve."""
    first = np.flatnonzero(run.solved)
    if not len(first):
        return np.zeros(0, dtype=int)
    k = np.arange(len(run.stamp_ns))
    return k[(k > first[0]) & run.planned & run.predicted & (run.counts > 0)]


def learned_weights(runs) -> list[dict]:
    out = []
    for scenario in SCENARIOS:
        used = [r.weights_used[_evaluated_frames(r)] for r in runs if r.scenario == scenario]
        used = np.concatenate(used) if used else np.zeros((0, 4))
        row = {"scenario": scenario, "frames": len(used)}
        mean = used.mean(axis=0) if len(used) else np.full(4, np.nan)
        paper = _rows(PAPER_WEIGHTS[scenario])
        for j, name in enumerate(COST_NAMES):
            row[name] = float(mean[j]) if len(used) else None
            row[f"paper_{name}"] = float(paper[j])
        row["largest"] = COST_NAMES[int(np.argmax(mean))] if len(used) else None
        row["paper_largest"] = COST_NAMES[int(np.argmax(paper))]
        out.append(row)
    return out


def _cosine(a, b) -> float:
    return float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))


def recovery(runs) -> list[dict]:
    out = []
    for scenario in SCENARIOS:
        used, hidden = [], []
        for r in runs:
            if r.scenario == scenario:
                k = _evaluated_frames(r)
                k = k[np.all(np.isfinite(r.hidden[k]), axis=1)]
                used.append(r.weights_used[k])
                hidden.append(r.hidden[k])
        used = np.concatenate(used) if used else np.zeros((0, 4))
        hidden = np.concatenate(hidden) if hidden else np.zeros((0, 4))
        row = {"scenario": scenario, "frames": len(used)}
        if len(used):
            lw, hw = used.mean(axis=0), hidden.mean(axis=0)
            per_frame = [_cosine(a, b) for a, b in zip(used, hidden)]
            row.update({"cosine": _cosine(lw, hw), "largest_learned": COST_NAMES[int(np.argmax(lw))],
                        "largest_hidden": COST_NAMES[int(np.argmax(hw))],
                        "argmax_agrees": bool(np.argmax(lw) == np.argmax(hw)),
                        "median_frame_cosine": float(np.median(per_frame)),
                        **{f"hidden_{n}": float(hw[j]) for j, n in enumerate(COST_NAMES)},
                        **{f"learned_{n}": float(lw[j]) for j, n in enumerate(COST_NAMES)}})
        out.append(row)
    return out


def selection(runs) -> tuple[list[dict], dict[str, dict[str, np.ndarray]]]:
    """(one row per scenario, per-frame key metrics per scenario and planner for the figure)."""
    out, series = [], {}
    for scenario in SCENARIOS:
        metric = KEY_METRIC[scenario]
        others = [s for s in SCENARIOS if s != scenario]
        optimal = joint = non = 0
        ours_series, theirs_series = [], {s: [] for s in others}
        for r in runs:
            if r.scenario != scenario:
                continue
            for k in _evaluated_frames(r):
                ours = key_metric(r, k, int(r.chosen[k]), metric)
                theirs = {s: key_metric(r, k, fixed_choice(r, k, PAPER_WEIGHTS[s]), metric) for s in others}
                best = min(theirs.values())
                if ours < best - TIE_TOLERANCE:
                    optimal += 1
                elif ours <= best + TIE_TOLERANCE:
                    joint += 1
                else:
                    non += 1
                ours_series.append(ours)
                for s in others:
                    theirs_series[s].append(theirs[s])
        n = optimal + joint + non
        out.append({"scenario": scenario, "key_metric": metric, "frames": n, "optimal": optimal, "joint_optimal": joint,
                    "non_optimal": non, "optimal_pct": 100.0 * optimal / n if n else None,
                    "joint_pct": 100.0 * joint / n if n else None,
                    "ours_is_optimal_pct": 100.0 * (optimal + joint) / n if n else None})
        series[scenario] = {"adaptive": np.array(ours_series), **{f"fixed:{s}": np.array(v) for s, v in theirs_series.items()}}
    return out, series


def candidates(runs) -> dict[str, list[dict]]:
    """Per scenario: the middle evaluated frame, one row per distinct chosen candidate."""
    tables = {}
    for scenario in SCENARIOS:
        run = next((r for r in runs if r.scenario == scenario and len(_evaluated_frames(r))), None)
        if run is None:
            continue
        frames = _evaluated_frames(run)
        k = int(frames[len(frames) // 2])
        s = run.frame(k)
        chooser = {"adaptive": int(run.chosen[k]), **{f"fixed:{n}": fixed_choice(run, k, PAPER_WEIGHTS[n])
                                                         for n in SCENARIOS}}
        rows = []
        for cand in sorted(set(chooser.values())):
            j = run.costs[s][cand]
            row = {"candidate": cand, "chosen_by": ", ".join(n for n, c in chooser.items() if c == cand),
                   "J_h": float(j[0]), "J_r": float(j[1]), "J_Γ": float(j[2]), "J_s": float(j[3])}
            for n in SCENARIOS:
                row[f"f_{n}"] = float(j @ _rows(PAPER_WEIGHTS[n]))
            row["f_adaptive"] = float(j @ run.weights_used[k])
            rows.append(row)
        tables[scenario] = rows
    return tables
