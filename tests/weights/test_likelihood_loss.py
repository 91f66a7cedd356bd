"""The likelihood objective (likelihood_loss.py): q from the distances, H(q, P) and its gradient with the
arithmetic shown, and the solver on it — one minimum from any start, the scale solved with the direction."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from planning.weights import WeightConfig, WeightFrame, WeightSolver, mixture_loss
from planning.weights.likelihood_loss import likelihood_loss, target_costs, target_probabilities
from planning.weights.weight_frame import PackedFrames
from tests.weights.chooser_frames import W_TRUE, chooser_frames, cosine

TWO = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])  # J_h = 0 and 1


def test_the_target_is_a_softmax_of_the_distances_or_the_nearest_candidates():
    packed = PackedFrames.of([WeightFrame.build(0, np.zeros((3, 4)), [1.0, 1.0, 2.0]),
                              WeightFrame.build(1, TWO, [1.0, 3.0])])
    # σ = 0: the nearest alone, a tie shared — (1/2, 1/2, 0) and (1, 0); padding 0
    np.testing.assert_allclose(target_probabilities(packed, 0.0), [[0.5, 0.5, 0.0], [1.0, 0.0, 0.0]])
    # σ = 1 m: q ∝ exp(−d) — (1, 1, e^−1) / (2 + e^−1) = (0.4223, 0.4223, 0.1554); (1, e^−2) / (1 + e^−2)
    e1, e2 = math.exp(-1.0), math.exp(-2.0)
    np.testing.assert_allclose(target_probabilities(packed, 1.0),
                               [[1 / (2 + e1), 1 / (2 + e1), e1 / (2 + e1)], [1 / (1 + e2), e2 / (1 + e2), 0.0]])


def test_the_loss_is_the_cross_entropy_of_the_selection_probabilities():
    # w_h = ln 3: P = softmax(−(0, ln 3)) = (3/4, 1/4); d = (1, 3) m
    packed = PackedFrames.of([WeightFrame.build(0, TWO, [1.0, 3.0])])
    w = np.array([math.log(3.0), 0.0, 0.0, 0.0])
    # σ = 0: q = (1, 0): H = −ln 3/4 = 0.2877 nats; ∂H/∂w_h = Σ (q − P) J = (0 − 1/4) · 1 = −0.25
    loss, grad = likelihood_loss(w, packed, target_costs(packed, target_probabilities(packed, 0.0)))
    assert loss == pytest.approx(-math.log(0.75))
    np.testing.assert_allclose(grad, [-0.25, 0.0, 0.0, 0.0], atol=1e-12)
    # σ = 1 m: q = (1, e^−2) / (1 + e^−2) = (0.8808, 0.1192): H = −(0.8808 ln 3/4 + 0.1192 ln 1/4) = 0.4186;
    # ∂H/∂w_h = 0.1192 − 0.25 = −0.1308
    q1 = math.exp(-2.0) / (1 + math.exp(-2.0))
    loss, grad = likelihood_loss(w, packed, target_costs(packed, target_probabilities(packed, 1.0)))
    assert loss == pytest.approx(-((1 - q1) * math.log(0.75) + q1 * math.log(0.25)))
    np.testing.assert_allclose(grad, [q1 - 0.25, 0.0, 0.0, 0.0], atol=1e-12)
    # the solver reports the distance the learned P expects as loss_m, eq. 18 (mixture_loss): 3/4 · 1 + 1/4 · 3
    assert mixture_loss(w, packed)[0] == pytest.approx(1.5)


def test_the_gradient_matches_finite_differences_over_frames_of_different_sizes():
    rng = np.random.default_rng(4)
    frames = [WeightFrame.build(i, rng.random((m, 4)), rng.random(m) * 5) for i, m in enumerate((40, 17, 60))]
    packed = PackedFrames.of(frames)
    q = target_costs(packed, target_probabilities(packed, 0.5))
    w = rng.random(4) * 5
    _, grad = likelihood_loss(w, packed, q)
    eps = 1e-6
    numeric = [(likelihood_loss(w + eps * e, packed, q)[0] - likelihood_loss(w - eps * e, packed, q)[0]) / (2 * eps)
               for e in np.eye(4)]
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-9)
    # padding changes nothing: the window's value is the mean of its frames' own
    alone = [likelihood_loss(w, p, target_costs(p, target_probabilities(p, 0.5)))[0]
             for p in (PackedFrames.of([f]) for f in frames)]
    assert likelihood_loss(w, packed, q)[0] == pytest.approx(np.mean(alone))


def _likelihood(**kw) -> WeightConfig:
    return WeightConfig(objective="likelihood", max_iterations=200, **kw)


def test_the_solver_finds_the_one_minimum_from_any_start():
    # convex: from equal weights and from (0.7, 0.1, 0.1, 0.1) the same solution to 1e-3
    # (measured (0.199, 0.449, 0.144, 0.208) both; the warm starts' objectives differ, 9.36 and 14.10 nats)
    a = WeightSolver(_likelihood(initial_weights=(0.25, 0.25, 0.25, 0.25))).solve(chooser_frames())
    b = WeightSolver(_likelihood(initial_weights=(0.7, 0.1, 0.1, 0.1))).solve(chooser_frames())
    assert a.ok and b.ok and a.objective == "likelihood"
    np.testing.assert_allclose(a.weights, b.weights, atol=1e-3)
    assert a.objective_value == pytest.approx(b.objective_value, abs=1e-6)
    assert a.start_objective_value != pytest.approx(b.start_objective_value)
    # ŵ reported (sum 1); Σw, the fitted sharpness, is the same minimum's (measured 24.0)
    assert sum(a.weights) == pytest.approx(1.0) and a.scale == pytest.approx(b.scale, rel=1e-3) and a.scale > 1.0


def test_the_nearest_candidates_target_recovers_the_chooser_and_a_wider_target_a_softer_softmax():
    # frames whose prediction is the candidate W_TRUE chooses, d = 3 ‖J − J*‖ (chooser_frames.py)
    sharp = WeightSolver(_likelihood(target_spread_m=0.0)).solve(chooser_frames())
    assert np.argmax(sharp.weights) == 1 and cosine(sharp.weights, W_TRUE) >= 0.99  # measured 0.997
    assert sharp.loss_m < 0.05  # eq. 18 at the solution: P all but one-hot on the predicted candidate (0.000 m)
    solved_w = np.array(sharp.weights) * sharp.scale  # loss_m is eq. 18 (mixture_loss) at the solved w itself
    packed = PackedFrames.of(chooser_frames())
    assert sharp.loss_m == pytest.approx(mixture_loss(solved_w, packed)[0], abs=1e-12)
    # the scale is solved: σ = 0.3 m → Σw ≈ 24, σ = 1 m → ≈ 5.2 (measured): a target spread wider gives P as wide
    mid = WeightSolver(_likelihood(target_spread_m=0.3)).solve(chooser_frames())
    wide = WeightSolver(_likelihood(target_spread_m=1.0)).solve(chooser_frames())
    assert sharp.scale > mid.scale > 3 * wide.scale > 0
    assert np.argmax(mid.weights) == 1 and np.argmax(wide.weights) == 1


def test_a_cost_no_frame_tells_apart_keeps_the_weight_it_started_with():
    # J_h, J_r, J_s equal on every candidate, J_Γ = 0, 0.02, 0.04 and the nearest candidate the first: the
    # likelihood does not depend on w_h, w_r, w_s (their gradient is 0), so they stay at the start, β × the base
    # row (18.4, 37.7, 27.2), and w_Γ grows until P matches q = (0.998, 0.0018, 0.0000) at σ = 0.3 m:
    # e^(−0.02 w_Γ) = 0.0018 / 0.998 → w_Γ = ln(554) / 0.02 ≈ 316 — ŵ_Γ ≈ 316 / (316 + 83) ≈ 0.79
    j = np.array([[0.1, 0.1, 0.0, 0.1], [0.1, 0.1, 0.02, 0.1], [0.1, 0.1, 0.04, 0.1]])
    frames = [WeightFrame.build(i * 100_000_000, j, [0.1, 2.0, 4.0]) for i in range(10)]
    sol = WeightSolver(_likelihood()).solve(frames)
    start = np.array(WeightConfig().initial_weights) / sum(WeightConfig().initial_weights) * 100.0
    w = np.array(sol.weights) * sol.scale
    np.testing.assert_allclose(w[[0, 1, 3]], start[[0, 1, 3]], rtol=1e-6)
    assert w[2] == pytest.approx(math.log(0.998 / 0.0018) / 0.02, rel=0.05) and 0.75 < sol.weights[2] < 0.83


def test_a_non_finite_likelihood_solve_is_refused_and_the_last_weights_kept():
    solver = WeightSolver(_likelihood())
    good = solver.solve(chooser_frames())
    huge = np.full((2, 4), 1e308)  # w · J overflows to inf for both candidates: softmax(−inf, −inf) is NaN
    sol = solver.solve([WeightFrame.build(10_000_000_000 + i, huge, [2.0, 1.0]) for i in range(3)])
    assert not sol.ok and "non-finite" in sol.reason and sol.weights == good.weights
    np.testing.assert_allclose(solver.current, good.weights)


def test_a_solution_too_flat_to_mean_anything_is_not_adopted():
    # σ = 1 m fits Σw ≈ 5.2 on these frames (above): below min_scale = 10 it is refused, the weights kept
    solver = WeightSolver(_likelihood(target_spread_m=1.0, min_scale=10.0))
    sol = solver.solve(chooser_frames())
    assert not sol.ok and sol.reason.startswith("not confident: the fitted scale Σw = 5.") and solver.failures == 1
    assert 5.0 < sol.scale < 5.5  # the scale it reached is on record (the /planning/weights channel logs it)
    start = np.array(WeightConfig().initial_weights)
    np.testing.assert_allclose(sol.weights, start / start.sum())  # none adopted yet: the initial direction
    # σ = 0.3 m fits Σw ≈ 24 on the same frames: adopted
    assert WeightSolver(_likelihood(target_spread_m=0.3, min_scale=10.0)).solve(chooser_frames()).ok


def test_the_likelihood_settings_are_checked():
    with pytest.raises(ValidationError, match="objective"):
        WeightConfig(objective="cross_entropy")
    with pytest.raises(ValidationError, match="target_spread_m"):
        WeightConfig(target_spread_m=-0.1)
    with pytest.raises(ValidationError, match="max_weight"):
        WeightConfig(max_weight=0.0)
