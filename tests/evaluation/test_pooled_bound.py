"""The pooled bound (lab/evaluation/pooled_bound.py): eq. 21's objective solved once over every frame of
each of the human's terrain classes recovers weights that the frames' choices were made with, class by
class, and the run it makes is graded as the learner's: each frame's weights and its argmin(J·ŵ + offset)."""

from __future__ import annotations

import numpy as np
import pytest

from lab.evaluation.pooled_bound import class_frames, pooled_run, pooled_weights
from lab.evaluation.replay_cache import ReplayedRun
from planning.weights.weight_config import WeightConfig

W_A = np.array([0.7, 0.1, 0.1, 0.1])  # class 0: height first
W_B = np.array([0.1, 0.1, 0.1, 0.7])  # class 4: smoothness first
SCALE = 10.0  # the Boltzmann chooser's inverse temperature Σw
NEAREST = WeightConfig(target_spread_m=0.0)  # q: all on the nearest candidate, so the choices are the data


def _run(frames_per_class: int = 300, m: int = 6, seed: int = 7) -> ReplayedRun:
    """Frames of class 0 then of class 4 (the first frame before the human's first decision: class −1, no
    learner frame). Each frame's candidates have costs uniform in [0, 1)⁴; the prediction lies on one
    drawn from softmax(−SCALE·ŵ·J) with the class's ŵ (d = 0 m), 1 m from every other."""
    rng = np.random.default_rng(seed)
    n = 1 + 2 * frames_per_class
    classes = np.r_[-1, np.zeros(frames_per_class, int), np.full(frames_per_class, 4)]
    costs = rng.random((n, m, 4))
    distances = np.ones((n, m))
    for k in range(1, n):
        w = W_A if classes[k] == 0 else W_B
        p = np.exp(-SCALE * costs[k] @ w)
        distances[k, rng.choice(m, p=p / p.sum())] = 0.0
    learner_counts = np.r_[0, np.full(n - 1, m)]
    hidden = np.array([np.full(4, np.nan)] + [W_A if c == 0 else W_B for c in classes[1:]])
    return ReplayedRun(
        "run000_cross", "cross", np.arange(n, dtype=np.int64) * 100_000_000, np.ones(n, bool), np.zeros(n, int),
        np.tile([0.25, 0.25, 0.25, 0.25], (n, 1)), np.ones(n, bool), np.ones(n), np.ones(n, bool), hidden, classes,
        np.full(n, m), costs.reshape(-1, 4), rng.random(n * m), np.zeros(n * m), distances.reshape(-1),
        learner_counts, costs[1:].reshape(-1, 4), distances[1:].reshape(-1))


def _cosine(a, b) -> float:
    return float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))


def test_frames_are_pooled_by_the_humans_terrain_class():
    groups = class_frames(_run(frames_per_class=5))
    # frame 0 holds no weight frame (class −1); frames 1–5 are class 0, 6–10 class 4
    assert groups == {0: [1, 2, 3, 4, 5], 4: [6, 7, 8, 9, 10]}


def test_each_class_recovers_the_weights_its_choices_were_made_with():
    solutions = pooled_weights(_run(), NEAREST)
    assert sorted(solutions) == [0, 4]
    a, b = np.asarray(solutions[0].weights), np.asarray(solutions[4].weights)
    # 300 Boltzmann choices among 6 candidates per class: the maximum-likelihood direction lies within a few
    # degrees of the one they were drawn with (measured 0.9994 for both; cos 0.995 ≈ 5.7°), its largest
    # weight that one's
    assert _cosine(a, W_A) > 0.995 and int(np.argmax(a)) == 0
    assert _cosine(b, W_B) > 0.995 and int(np.argmax(b)) == 3
    # … and the two classes' directions are told apart: W_A·W_B / (|W_A||W_B|) = 0.17 / 0.52 = 0.33
    assert _cosine(a, b) < 0.5
    # the scale is fitted too (the likelihood solves w itself): near the chooser's Σw = 10 (measured 11.4, 11.2)
    assert solutions[0].scale == pytest.approx(SCALE, rel=0.2)
    assert solutions[4].scale == pytest.approx(SCALE, rel=0.2)


def test_the_pooled_run_plans_every_frame_of_a_class_with_its_weights():
    run = _run(frames_per_class=40)
    pooled, solutions = pooled_run(run, NEAREST)
    for k in range(1, len(run.stamp_ns)):
        w = np.asarray(solutions[int(run.hidden_class[k])].weights)
        assert np.array_equal(pooled.weights_used[k], w)
        s = run.frame(k)
        assert pooled.chosen[k] == int(np.argmin(run.costs[s] @ w + run.offsets[s]))  # replay_cache's choice
    # frame 0 (class −1: no pooled solution) keeps the replay's weights and choice
    assert np.array_equal(pooled.weights_used[0], run.weights_used[0]) and pooled.chosen[0] == run.chosen[0]
    assert np.array_equal(run.chosen, np.zeros(len(run.chosen), int))  # the input run is not changed


def test_an_uninformative_class_is_kept_not_refused():
    # every candidate of every frame costs the same: no weight changes P, so the scale stays where the solve
    # starts; the onboard learner would refuse such a window (Σw < min_scale), the bound reports it
    run = _run(frames_per_class=10)
    flat = ReplayedRun(**{**run.__dict__, "learner_costs": np.full_like(run.learner_costs, 0.5)})
    solutions = pooled_weights(flat, NEAREST.model_copy(update={"initial_weights": (0.4, 0.3, 0.2, 0.1)}))
    assert sorted(solutions) == [0, 4]
    assert solutions[0].weights == pytest.approx((0.4, 0.3, 0.2, 0.1))
