"""L-BFGS-B on eq. 21 with eq. 18's expected distance (the paper's objective; the likelihood's own tests are in
test_likelihood_loss.py): the weights that put the probability on the candidates nearest the prediction;
refused solves keep the last good weights; the learner's window, its thread and its counted rejections."""

from __future__ import annotations

import numpy as np
import pytest

from planning.weights import WeightConfig, WeightFrame, WeightSolver
from planning.weights.weight_learner import WeightLearner
from tests.weights.chooser_frames import W_TRUE, chooser_frames, cosine

PAPER = WeightConfig(objective="expected_distance")


def test_the_solution_recovers_the_weights_that_chose_the_predicted_candidates():
    frames = chooser_frames()
    sol = WeightSolver(WeightConfig(objective="expected_distance", max_iterations=200)).solve(frames)
    w = np.array(sol.weights)
    assert sol.ok and sol.loss_m < 0.5 * sol.start_loss_m
    assert sum(sol.weights) == pytest.approx(1.0) and sol.scale == 100.0  # ŵ reported, β the sharpness
    assert np.argmax(w) == 1 and cosine(w, W_TRUE) >= 0.98  # measured 0.993 at β = 100
    # the candidate the learned weights select is the predicted one in most frames (measured 7 of 10)
    assert sum(np.argmin(f.costs @ w) == np.argmin(f.costs @ W_TRUE) for f in frames) >= 6
    assert all(0.0 <= x for x in sol.weights) and sol.candidates == 4000 and sol.frames == 10


def test_a_sharper_softmax_recovers_the_direction_better():
    # the temperature is fixed, not solved for (weight_config.py): measured cosine 0.80 at β = 20, 0.99 at 100
    cos = [cosine(WeightSolver(WeightConfig(objective="expected_distance", inverse_temperature=b,
                                            max_iterations=200)).solve(chooser_frames()).weights,
                  W_TRUE) for b in (20.0, 100.0)]
    assert cos[0] < cos[1] and cos[1] >= 0.98


def test_a_solve_starts_from_the_last_solution():
    solver = WeightSolver(PAPER)
    first = solver.solve(chooser_frames())
    np.testing.assert_allclose(solver.current, first.weights)  # the next start: where this one ended
    again = solver.solve(chooser_frames())  # the same window again: it goes on from there, never back
    assert again.start_loss_m == pytest.approx(first.loss_m) and again.loss_m <= first.loss_m


def test_a_non_finite_solve_is_refused_and_the_last_weights_kept():
    solver = WeightSolver(PAPER)
    good = solver.solve(chooser_frames())
    # costs of 1e308 are finite, but β · ŵ · J overflows to inf for every candidate: softmax(−inf, −inf) is NaN
    huge = np.full((2, 4), 1e308)
    bad = [WeightFrame.build(10_000_000_000 + i, huge, [2.0, 1.0]) for i in range(3)]
    sol = solver.solve(bad)
    assert not sol.ok and "non-finite" in sol.reason and solver.failures == 1
    assert sol.weights == good.weights  # the planner keeps the last good weights
    np.testing.assert_allclose(solver.current, good.weights)  # and the next solve starts from them


def test_the_learner_windows_the_last_n_frames_and_rejects_old_ones():
    learner = WeightLearner(WeightConfig(window_frames=4), threaded=False)
    frames = chooser_frames(n=6)
    for f in frames:
        sol = learner.submit(f)
    assert sol.frames == 4 and sol.stamp_ns == frames[-1].stamp_ns and learner.solves == 6
    assert learner.submit(frames[2]) is None and learner.rejected_frames == 1  # older than the newest: refused
    # a frame 2.5 s after the newest: the window's others are older than max_frame_age_s = 2 s and leave it
    late = chooser_frames(n=1, start_ns=frames[-1].stamp_ns + 2_500_000_000, seed=5)[0]
    assert learner.submit(late).frames == 1
    assert learner.latest() is learner.last()


def test_the_threaded_learner_gives_the_inline_learners_weights():
    frames = chooser_frames(n=5, seed=2)
    inline = WeightLearner(WeightConfig(), threaded=False)
    for f in frames:
        expected = inline.submit(f)
    threaded = WeightLearner(WeightConfig(), threaded=True)
    try:
        for f in frames:
            threaded.submit(f)
            assert threaded.wait_idle(5.0)  # one solve per frame, as inline
        assert threaded.latest().weights == expected.weights and threaded.solves == 5
        assert threaded._thread.name == "weight-learner" and threaded._thread.is_alive()
    finally:
        threaded.close()
    assert not threaded._thread.is_alive()
