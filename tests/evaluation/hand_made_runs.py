"""Replayed runs built by hand: each frame's candidates with the costs, the chosen row and the route offsets a
test works out on paper, in place of a replay of a recorded run. Used by
tests/evaluation/test_weight_experiments.py (the selection counts) and tests/evaluation/test_selection_bound.py
(the search over the weight simplex), which grade the same kind of frames."""

from __future__ import annotations

import numpy as np

from lab.evaluation.replay_cache import ReplayedRun


def hand_made_run(scenario, costs_per_frame, chosen, route_offsets, hidden=(0.2, 0.5, 0.2, 0.1),
                  used=(0.1, 0.6, 0.2, 0.1)):
    """A replayed run of hand-made frames: frame 0 is the first solve, frames 1… are evaluated."""
    n = len(costs_per_frame)
    counts = np.array([len(c) for c in costs_per_frame])
    return ReplayedRun(
        "run000_" + scenario, scenario, np.arange(n, dtype=np.int64) * 100_000_000, np.ones(n, bool),
        np.asarray(chosen), np.tile(used, (n, 1)), np.r_[True, np.zeros(n - 1, bool)], np.full(n, 1.0),
        np.ones(n, bool), np.tile(hidden, (n, 1)), np.zeros(n, int), counts,
        np.concatenate(costs_per_frame), np.zeros(counts.sum()), np.concatenate(route_offsets),
        np.zeros(counts.sum()), np.zeros(n, int), np.zeros((0, 4)), np.zeros(0))
