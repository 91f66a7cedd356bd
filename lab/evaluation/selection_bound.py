"""What selection (paper §5.3.4; weight_experiments.selection) any weights could reach on a scenario's frames —
a bound that is one, beside the adaptive planner's own share.

- ``single``: the most frames any one fixed weight vector makes *strictly* better than the compared rows
  (``optimal``), searched over the simplex (w_h + w_r + w_Γ + w_s = 1 on a grid of ``step``; the planner
  reads w/Σw, so the simplex holds every planner a fixed w gives), and that vector. The share of optimal
  or joint optimal frames is no bound worth the name where one row is compared: that row's own weights tie
  it on every frame.
- ``per_frame``: the share of frames where *some* vector of that grid chooses a candidate strictly better
  than the best compared row's — what a learner free to pick new weights every frame could reach with these
  candidates and costs. No learner of eq. 21's form exceeds it; the adaptive planner's optimal share is read
  against it.

Both grade exactly as ``selection`` does (TIE_TOLERANCE), on the same frames and candidates.
"""

from __future__ import annotations

import itertools

import numpy as np

from lab.evaluation.weight_experiments import (
    KEY_METRIC,
    PAPER_COMPARED,
    SCENARIOS,
    TIE_TOLERANCE,
    _evaluated_frames,
    candidate_metrics,
    fixed_choice,
    key_metric,
)
from planning.paper_weights import PAPER_WEIGHTS

STEP = 0.05


def simplex_grid(step: float = STEP) -> np.ndarray:
    """Every (w_h, w_r, w_Γ, w_s) ≥ 0 with sum 1 on a grid of ``step`` (1 / step an integer), (n, 4)."""
    n = round(1.0 / step)
    if not np.isclose(n * step, 1.0):
        raise ValueError(f"the simplex grid step must divide 1, got {step}")
    rows = [(a, b, c, n - a - b - c) for a, b, c in itertools.product(range(n + 1), repeat=3) if a + b + c <= n]
    return np.array(rows, dtype=np.float64) / n


def selection_bound(runs, compared: dict[str, tuple[str, ...]] = PAPER_COMPARED, step: float = STEP) -> list[dict]:
    """One row per scenario: frames, ``single_pct`` and ``single_w`` (the best single vector's strictly
    better share and the vector), ``per_frame_pct``."""
    grid = simplex_grid(step)
    out = []
    for scenario in SCENARIOS:
        metric = KEY_METRIC[scenario]
        good_by_w = np.zeros(len(grid), dtype=np.int64)  # frames each vector makes strictly better
        any_good, frames = 0, 0
        for r in runs:
            if r.scenario != scenario:
                continue
            for k in _evaluated_frames(r):
                s = r.frame(k)
                best = min(key_metric(r, k, fixed_choice(r, k, PAPER_WEIGHTS[c]), metric) for c in compared[scenario])
                choices = np.argmin(r.costs[s] @ grid.T + r.offsets[s][:, None], axis=0)  # (n,) each vector's pick
                good = candidate_metrics(r, k, metric)[choices] < best - TIE_TOLERANCE
                good_by_w += good
                any_good += bool(good.any())
                frames += 1
        row = {"scenario": scenario, "frames": frames, "grid_step": step}
        if frames:
            j = int(np.argmax(good_by_w))
            row.update({"single_pct": 100.0 * good_by_w[j] / frames,
                        "single_w": "(" + ", ".join(f"{w:.2f}" for w in grid[j]) + ")",
                        "per_frame_pct": 100.0 * any_good / frames})
        out.append(row)
    return out
