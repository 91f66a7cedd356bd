"""The paper's weight experiments (§5.3) and the recovery of the simulated human's weights, from the
adaptive replays of a MANNED collection (lab/evaluation/replay_cache.py).

- ``learned_weights``: per scenario, the mean of the weights the adaptive planner planned with once the
  learner had solved (the paper's Table of optimal human-like weights), beside the paper's row.
- ``recovery`` (beyond the paper): those against the human's hidden weights over the same frames — the
  cosine similarity of the mean weights, whether the largest is the same, and the median per-frame
  cosine.
- ``selection`` (paper §5.3.4): per frame, the scenario's key metric of the candidate the adaptive
  weights chose against those the compared fixed rows chose on the same candidates: optimal (strictly
  best), joint optimal (tied best: the same candidate), non-optimal. Key metric (docs/design.md §7): ramp /
  undulate — height variation (J_h, mean |slope|); rough / cross — roughness (J_r, m²); base /
  long_curve — mean deviation from the route (metres). The compared rows are the paper's
  (``PAPER_COMPARED``, the fixed rows of its candidate-cost tables C_1–C_6: base against ramp's row; ramp
  and cross against base's; long_curve against base's and cross's; undulate and rough against base's and
  each other's); the same counts against
  every other scenario's row (the ``*_all`` columns) are stricter than the paper: they include the
  row of the sibling scenario that weights the key cost even more (rough's w_r 0.797 on cross, whose
  key metric is roughness; undulate's w_h on ramp), which the human's own weights do not beat either
  (measured: 50–97 % with the hidden weights themselves). The ``hidden_*`` columns grade, the same way, the
  candidate the human's own hidden weights (its latest decision's, /ground_truth/human) choose among the
  frame's candidates: what a learner that recovered the human exactly would score — the selection target's
  reach for a human-like planner on these candidates.
- ``candidates``: one frame per scenario (the middle of its predicted frames): the candidates each
  planner chose, their four costs and their totals under every scenario's weights (the paper's
  candidate-cost tables).
"""

from __future__ import annotations

import numpy as np

from lab.evaluation.paired_difference import paired_difference
from planning.costs.cost_config import NormalisationConfig
from planning.paper_weights import PAPER_WEIGHTS

SCENARIOS = tuple(PAPER_WEIGHTS)
COST_NAMES = ("w_h", "w_r", "w_Γ", "w_s")
KEY_METRIC = {"ramp": "height", "undulate": "height", "rough": "roughness", "cross": "roughness",
              "base": "deviation", "long_curve": "deviation"}
TIE_TOLERANCE = 1e-9
# Paper §5.3: the fixed-weight planners each scenario's candidate-cost table compares (tables C_1–C_6:
# Straight — Base, Ramp; Ramp — line, ramp; Cross — Base, Cross; Long_curve — Base, Cross, Long_curve;
# Undulate and Rough — Base, Undulate, Rough), less the scenario's own row (the adaptive planner's role).
PAPER_COMPARED = {"base": ("ramp",), "ramp": ("base",), "cross": ("base",), "long_curve": ("base", "cross"),
                  "undulate": ("base", "rough"), "rough": ("base", "undulate")}


def _rows(w) -> np.ndarray:
    w = np.asarray(w, dtype=np.float64)
    return w / w.sum(axis=-1, keepdims=True)


def fixed_choice(run, k: int, weights) -> int:
    """The candidate of frame k that fixed ``weights`` choose: argmin(J @ w/Σw + offset) (replay_cache.py)."""
    s = run.frame(k)
    return int(np.argmin(run.costs[s] @ _rows(weights) + run.offsets[s]))


def candidate_metrics(run, k: int, metric: str) -> np.ndarray:
    """The key metric of every candidate of frame k, (m,): J_h or J_r in their physical units, or the metres
    off the route."""
    s = run.frame(k)
    scales = NormalisationConfig().scales
    if metric == "height":
        return run.costs[s][:, 0] * scales[0]
    if metric == "roughness":
        return run.costs[s][:, 1] * scales[1]
    return np.asarray(run.route_offset_m[s], dtype=np.float64)


def key_metric(run, k: int, candidate: int, metric: str) -> float:
    return float(candidate_metrics(run, k, metric)[candidate])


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


EQUAL_WEIGHTS = np.full(4, 0.25)
RECOVERY_BLOCK_FRAMES = 60  # bootstrap blocks of 60 consecutive frames (6 s at 10 Hz: one prediction horizon)


def recovery(runs) -> list[dict]:
    """Per scenario, the learned weights against the simulated human's hidden ones over the evaluated frames:
    the cosine of the means, the argmax, the median cosine per frame — and the same per-frame cosine of equal
    weights (¼ each, learned from nothing), paired frame by frame with the learner's, its mean difference and
    95 % interval bootstrapped over blocks of ``RECOVERY_BLOCK_FRAMES`` frames within each run
    (paired_difference). ``against_equal_weights`` says "better" only where that interval lies above 0,
    "no better" where it holds 0, "worse" where it lies below."""
    out = []
    for scenario in SCENARIOS:
        used, hidden, run_ids = [], [], []
        for j, r in enumerate(runs):
            if r.scenario == scenario:
                k = _evaluated_frames(r)
                k = k[np.all(np.isfinite(r.hidden[k]), axis=1)]
                used.append(r.weights_used[k])
                hidden.append(r.hidden[k])
                run_ids.append(np.full(len(k), j))
        used = np.concatenate(used) if used else np.zeros((0, 4))
        hidden = np.concatenate(hidden) if hidden else np.zeros((0, 4))
        run_ids = np.concatenate(run_ids) if run_ids else np.zeros(0, dtype=int)
        row = {"scenario": scenario, "frames": len(used)}
        if len(used):
            lw, hw = used.mean(axis=0), hidden.mean(axis=0)
            per_frame = np.array([_cosine(a, b) for a, b in zip(used, hidden)])
            equal_per_frame = np.array([_cosine(EQUAL_WEIGHTS, b) for b in hidden])
            versus = paired_difference(per_frame, equal_per_frame, run_ids, block=RECOVERY_BLOCK_FRAMES)
            row.update({"cosine": _cosine(lw, hw), "largest_learned": COST_NAMES[int(np.argmax(lw))],
                        "largest_hidden": COST_NAMES[int(np.argmax(hw))],
                        "argmax_agrees": bool(np.argmax(lw) == np.argmax(hw)),
                        "median_frame_cosine": float(np.median(per_frame)),
                        "uniform_cosine": _cosine(np.ones(4), hw),
                        "equal_frame_cosine": float(np.mean(equal_per_frame)),
                        "learned_frame_cosine": float(np.mean(per_frame)),
                        "versus_equal": versus.mean, "versus_equal_low": versus.low, "versus_equal_high": versus.high,
                        "against_equal_weights": _against_equal(versus),
                        **{f"hidden_{n}": float(hw[j]) for j, n in enumerate(COST_NAMES)},
                        **{f"learned_{n}": float(lw[j]) for j, n in enumerate(COST_NAMES)}})
        out.append(row)
    return out


def _against_equal(versus) -> str:
    if not np.isfinite(versus.low):
        return "no interval (one block of frames)"
    if versus.low > 0:
        return "better"
    if versus.high < 0:
        return "worse"
    return "no better"


def selection(runs, compared: dict[str, tuple[str, ...]] = PAPER_COMPARED
              ) -> tuple[list[dict], dict[str, dict[str, np.ndarray]]]:
    """(one row per scenario, per-frame key metrics per scenario and planner for the figure). Counts
    against ``compared[scenario]``'s rows; the ``*_all`` counts against every other scenario's row."""
    out, series = [], {}
    for scenario in SCENARIOS:
        metric = KEY_METRIC[scenario]
        others = [s for s in SCENARIOS if s != scenario]
        unknown = set(compared[scenario]) - set(others)
        if unknown:
            raise ValueError(f"selection of {scenario}: compared rows {sorted(unknown)} are not other scenarios")
        counts = {"paper": [0, 0, 0], "all": [0, 0, 0]}
        human = {"paper": [0, 0, 0], "all": [0, 0, 0]}  # the human's hidden weights choosing on the same candidates
        ours_series, theirs_series = [], {s: [] for s in others}
        for r in runs:
            if r.scenario != scenario:
                continue
            for k in _evaluated_frames(r):
                ours = key_metric(r, k, int(r.chosen[k]), metric)
                theirs = {s: key_metric(r, k, fixed_choice(r, k, PAPER_WEIGHTS[s]), metric) for s in others}
                hidden = (key_metric(r, k, fixed_choice(r, k, r.hidden[k]), metric)
                          if np.all(np.isfinite(r.hidden[k])) and r.hidden[k].sum() > 0 else None)
                for name, rows in (("paper", compared[scenario]), ("all", others)):
                    best = min(theirs[s] for s in rows)
                    counts[name][_grade(ours, best)] += 1
                    if hidden is not None:
                        human[name][_grade(hidden, best)] += 1
                ours_series.append(ours)
                for s in others:
                    theirs_series[s].append(theirs[s])
        row = {"scenario": scenario, "key_metric": metric, "compared": ", ".join(compared[scenario])}
        for name, suffix in (("paper", ""), ("all", "_all")):
            optimal, joint, non = counts[name]
            n = optimal + joint + non
            row.update({f"frames{suffix}": n, f"optimal{suffix}": optimal, f"joint_optimal{suffix}": joint,
                        f"non_optimal{suffix}": non, f"optimal_pct{suffix}": 100.0 * optimal / n if n else None,
                        f"joint_pct{suffix}": 100.0 * joint / n if n else None,
                        f"ours_is_optimal_pct{suffix}": 100.0 * (optimal + joint) / n if n else None})
            h_optimal, h_joint, h_non = human[name]
            h_n = h_optimal + h_joint + h_non
            row.update({f"hidden_frames{suffix}": h_n,
                        f"hidden_is_optimal_pct{suffix}": 100.0 * (h_optimal + h_joint) / h_n if h_n else None})
        del row["frames_all"], row["hidden_frames_all"]  # the same frames
        out.append(row)
        series[scenario] = {"adaptive": np.array(ours_series), **{f"fixed:{s}": np.array(v) for s, v in theirs_series.items()}}
    return out, series


def _grade(ours: float, best_of_theirs: float) -> int:
    """0 optimal (strictly better than the best compared choice), 1 joint optimal (tied), 2 non-optimal."""
    if ours < best_of_theirs - TIE_TOLERANCE:
        return 0
    return 1 if ours <= best_of_theirs + TIE_TOLERANCE else 2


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
