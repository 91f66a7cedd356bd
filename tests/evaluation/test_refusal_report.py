"""The learner's refusals counted by cause and by what the window held (lab/evaluation/refusal_report.py), on
hand-made learner frames whose fit can be worked out: the prediction on the candidate cheapest in J_h, or
far from every candidate and nearest the costliest."""

from __future__ import annotations

import numpy as np

from lab.evaluation.refusal_report import refusal_rows, run_solves, window_kind
from lab.evaluation.replay_cache import ReplayedRun
from planning.weights.weight_frame import WeightFrame

M = 30  # candidates per frame: "many" (≥ 20)
FRAMES = 15


def learner_run(name: str, costs: list[np.ndarray], distances: list[np.ndarray]) -> ReplayedRun:
    """A replayed run whose every frame was planned and gave the learner ``costs[k]`` (M, 4), ``distances[k]``."""
    n = len(costs)
    counts = np.full(n, M)
    return ReplayedRun(
        name, "rough", np.arange(n, dtype=np.int64) * 100_000_000, np.ones(n, bool), np.zeros(n, int),
        np.tile((0.25, 0.25, 0.25, 0.25), (n, 1)), np.zeros(n, bool), np.full(n, np.nan), np.ones(n, bool),
        np.full((n, 4), np.nan), np.full(n, -1), counts, np.concatenate(costs), np.zeros(n * M), np.zeros(n * M),
        np.concatenate(distances), counts, np.concatenate(costs), np.concatenate(distances))


def test_a_window_is_few_or_many_and_near_or_far_by_its_medians():
    def frame(m: int, nearest: float) -> WeightFrame:  # m candidates, the nearest ``nearest`` m off, the rest 1 m more
        return WeightFrame(0, np.zeros((m, 4)), np.full(m, nearest + 1.0) - np.eye(1, m)[0])

    # candidates 10, 30, 30 → median 30 ≥ 20: many; nearest 0.5, 2, 2 m → median 2 > 1 m: far
    assert window_kind([frame(10, 0.5), frame(30, 2.0), frame(30, 2.0)]) == "many, far"
    # candidates 10, 10, 30 → median 10 < 20: few; nearest 0.5, 0.5, 2 → median 0.5 ≤ 1 m: near
    assert window_kind([frame(10, 0.5), frame(10, 0.5), frame(30, 2.0)]) == "few, near"


def test_refusals_split_a_prediction_the_costs_explain_from_one_they_contradict():
    rng = np.random.default_rng(3)
    near_costs, near_d, far_costs, far_d = [], [], [], []
    for _ in range(FRAMES):
        c = rng.uniform(0.0, 1.0, (M, 4))
        # near: the prediction runs along the candidate least in J_h (0.1 m), the others 2–4 m off → a w_h fit
        d = rng.uniform(2.0, 4.0, M)
        d[np.argmin(c[:, 0])] = 0.1
        near_costs.append(c)
        near_d.append(d)
        # far: every candidate ≥ 1.5 m off, the nearest the costliest on all four → no weight makes it likelier
        c2 = c.copy()
        worst = np.argmax(c2.sum(axis=1))
        c2[worst] = 1.0
        d2 = rng.uniform(3.0, 5.0, M)
        d2[worst] = 1.5
        far_costs.append(c2)
        far_d.append(d2)
    near, far = learner_run("run000_rough", near_costs, near_d), learner_run("run001_rough", far_costs, far_d)
    near_solves, far_solves = run_solves(near), run_solves(far)
    assert len(near_solves) == len(far_solves) == FRAMES  # one solve per frame, inline
    assert all(ok for ok, _, kind in near_solves) and {k for *_, k in near_solves} == {"many, near"}
    assert not any(ok for ok, _, _ in far_solves) and {k for *_, k in far_solves} == {"many, far"}
    (row,) = refusal_rows([near, far])
    assert row["solves"] == 2 * FRAMES and row["refused"] == FRAMES and row["refused_pct"] == 50.0
    assert row["many_near_pct_of_solves"] == 50.0 and row["many_near_refused_pct"] == 0.0
    assert row["many_far_pct_of_solves"] == 50.0 and row["many_far_refused_pct"] == 100.0
    assert np.isnan(row["few_near_refused_pct"])  # no solve of that kind
    assert row["cause_not_confident"] + row["cause_no_direction"] == FRAMES  # a flat fit, either way
