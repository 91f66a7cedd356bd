"""Eqs. 16–21: the distance, the mixture-of-experts loss and its gradient, with the arithmetic shown."""

from __future__ import annotations

import numpy as np
import pytest

from planning.weights import WeightFrame, mixture_loss, trajectory_distances
from planning.weights.mixture_loss import selection_probabilities
from planning.weights.weight_frame import PackedFrames


def test_the_distance_is_the_mean_point_to_point_distance():
    pred = np.zeros((4, 2))
    cands = np.zeros((2, 4, 2))
    cands[0] += (3.0, 4.0)  # every point 5 m away
    cands[1, 2:] = (0.0, 2.0)  # two of four points 2 m away: mean 1 m
    np.testing.assert_allclose(trajectory_distances(cands, pred), [5.0, 1.0])
    cands[1, 0, 0] = np.nan
    assert trajectory_distances(cands, pred)[1] == np.inf  # never a NaN probability later
    with pytest.raises(ValueError, match=r"the prediction must be \(H, 2\) = \(4, 2\)"):
        trajectory_distances(cands, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="1 non-finite"):
        trajectory_distances(cands, np.array([[0, 0], [0, np.inf], [0, 0], [0, 0]]))


def test_the_loss_is_the_probability_weighted_distance():
    # Two candidates, J_h = 0 and 1, w_h = ln 3: P = softmax(−(0, ln 3)) = (3/4, 1/4); d = (1, 3) m:
    # L = 3/4 · 1 + 1/4 · 3 = 1.5 m. Gradient: −Σ P (d − L) J = −(1/4 · (3 − 1.5) · 1) = −0.375 in w_h.
    costs = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])
    frame = WeightFrame.build(0, costs, [1.0, 3.0])
    w = np.array([np.log(3.0), 0.0, 0.0, 0.0])
    np.testing.assert_allclose(selection_probabilities(w, costs), [0.75, 0.25])
    loss, grad = mixture_loss(w, PackedFrames.of([frame]))
    assert loss == pytest.approx(1.5)
    np.testing.assert_allclose(grad, [-0.375, 0.0, 0.0, 0.0], atol=1e-12)


def test_the_gradient_matches_finite_differences_over_frames_of_different_sizes():
    rng = np.random.default_rng(3)
    frames = [WeightFrame.build(i, rng.random((m, 4)), rng.random(m) * 5) for i, m in enumerate((40, 17, 60))]
    packed = PackedFrames.of(frames)
    w = rng.random(4) * 5
    _, grad = mixture_loss(w, packed)
    eps = 1e-6
    numeric = [(mixture_loss(w + eps * e, packed)[0] - mixture_loss(w - eps * e, packed)[0]) / (2 * eps)
               for e in np.eye(4)]
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-9)
    # the padded evaluation equals the mean of the frames evaluated one by one
    alone = np.mean([mixture_loss(w, PackedFrames.of([f]))[0] for f in frames])
    assert mixture_loss(w, packed)[0] == pytest.approx(alone)


def test_a_frame_keeps_only_candidates_with_finite_costs_and_distance():
    costs = np.array([[0.1, 0, 0, 0], [np.inf, 0, 0, 0], [0.2, 0, 0, 0], [0.3, np.nan, 0, 0]])
    # row 1: an inf cost, row 3: a NaN cost → rows 0 and 2 kept, 2 dropped
    f = WeightFrame.build(5, costs, [1.0, 2.0, 3.0, 4.0])
    assert len(f) == 2 and f.dropped == 2 and np.all(np.isfinite(f.costs))
    np.testing.assert_array_equal(f.distances_m, [1.0, 3.0])
    # row 2's distance inf as well: 1 of 4 left — one candidate says nothing about w
    with pytest.raises(ValueError, match="at least 2 candidates .* 1 of 4"):
        WeightFrame.build(5, costs, [1.0, 2.0, np.inf, 4.0])
    with pytest.raises(ValueError, match=r"costs \(m, 4\) and distances \(m,\)"):
        WeightFrame.build(0, np.zeros((3, 3)), np.zeros(3))
