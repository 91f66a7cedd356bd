"""The planner's weights are a first-order low-pass of the learner's solutions (weight_low_pass.py):
the arithmetic of one update, the time constant over many, τ = 0 as the paper, and the learner publishing
the low-passed weights while it warm-starts from, and logs, the window's own solution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.weights import WeightConfig, WeightFrame
from planning.weights.weight_learner import WeightLearner
from planning.weights.weight_low_pass import WeightLowPass

BASE_ROW = np.array([0.184, 0.377, 0.167, 0.272])  # the paper's base row, sum 1.000
DEVIATION_ONLY = (0.0, 0.0, 1.0, 0.0)
S = 1_000_000_000  # ns per second


def test_one_update_moves_the_share_one_minus_exp_of_dt_over_tau():
    lp = WeightLowPass(2.0, BASE_ROW)
    assert lp.gain(0.1) == pytest.approx(1.0 - math.exp(-0.05))  # 0.04877
    lp.update(DEVIATION_ONLY, 0, -int(0.9 * S))  # first: its window's span, 0.9 s: gain 1 − e^−0.45 = 0.3624
    first = BASE_ROW + (1.0 - math.exp(-0.45)) * (np.array(DEVIATION_ONLY) - BASE_ROW)
    np.testing.assert_allclose(lp.weights, first, atol=1e-12)  # w_Γ 0.167 + 0.3624 · 0.833 = 0.4689
    w = lp.update(DEVIATION_ONLY, int(0.1 * S), 0)  # 0.1 s later (the window start is ignored now)
    np.testing.assert_allclose(w, first + (1.0 - math.exp(-0.05)) * (np.array(DEVIATION_ONLY) - first), atol=1e-12)
    assert sum(w) == pytest.approx(1.0) and min(w) >= 0.0  # still a direction


def test_a_constant_solution_is_approached_with_the_time_constant():
    lp = WeightLowPass(2.0, BASE_ROW)
    lp.update(DEVIATION_ONLY, 0, 0)  # a one-frame window: span 0, gain 0 — the start is kept
    np.testing.assert_allclose(lp.weights, BASE_ROW, atol=1e-12)
    for k in range(1, 21):  # 10 Hz for τ = 2 s
        lp.update(DEVIATION_ONLY, k * S // 10, 0)
    # the distance left is e^(−2 s / 2 s) = 0.368 of the start's: w_Γ = 1 − 0.833 · 0.368 = 0.6935
    assert lp.weights[2] == pytest.approx(1.0 - (1.0 - 0.167) * math.exp(-1.0), abs=1e-9)
    assert lp.weights[0] == pytest.approx(0.184 * math.exp(-1.0), abs=1e-9)


def test_without_a_time_constant_each_solution_is_used_as_it_comes():
    lp = WeightLowPass(0.0, BASE_ROW)
    assert lp.update(DEVIATION_ONLY, 5, 0) == DEVIATION_ONLY and lp.gain(0.0) == 1.0


def test_a_bad_time_constant_or_start_is_refused_by_name():
    with pytest.raises(ValueError, match="time constant"):
        WeightLowPass(-1.0, BASE_ROW)
    with pytest.raises(ValueError, match="initial weights"):
        WeightLowPass(2.0, (0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="initial weights"):
        WeightLowPass(2.0, (0.5, float("nan"), 0.2, 0.3))


PAPER = WeightConfig(objective="expected_distance")  # eq. 18's solutions sit on the simplex's vertices


def _deviation_frames(n: int, start_ns: int = 0) -> list[WeightFrame]:
    """Frames whose nearest candidate is the one of least deviation J_Γ and no other cost tells them
    apart: eq. 18's solution is (0, 0, 1, 0) (the likelihood leaves the costs no frame tells apart where
    they started: test_likelihood_loss.py)."""
    out = []
    for i in range(n):
        j = np.array([[0.1, 0.1, 0.0, 0.1], [0.1, 0.1, 0.02, 0.1], [0.1, 0.1, 0.04, 0.1]])
        out.append(WeightFrame.build(start_ns + i * S // 10, j, [0.1, 2.0, 4.0]))
    return out


def test_the_learner_publishes_the_low_pass_and_warm_starts_from_the_solution():
    learner = WeightLearner(PAPER.model_copy(update={"smoothing_time_s": 2.0}), threaded=False)  # off by default
    frames = _deviation_frames(10)
    for f in frames:
        sol = learner.submit(f)
    assert sol.ok and sol.solved_weights[2] > 0.99  # each window's own minimiser: deviation alone
    np.testing.assert_allclose(learner.solver.current, sol.solved_weights)  # the next solve starts there
    # published: the low-pass from the paper's base row over 0.9 s (the 10 solves' newest frames 0 … 0.9 s;
    # the first at its one-frame window's span 0): w_Γ = 1 − (1 − 0.167) e^(−0.9/2) = 0.4689 (solved ≈ 1)
    assert sol.weights[2] == pytest.approx(1.0 - (1.0 - 0.167) * math.exp(-0.45), abs=0.01)
    assert learner.latest().weights == sol.weights and sum(sol.weights) == pytest.approx(1.0)


def test_by_default_the_planner_gets_each_solution_as_it_comes():
    learner = WeightLearner(PAPER, threaded=False)  # smoothing_time_s = 0
    for f in _deviation_frames(3):
        sol = learner.submit(f)
    assert sol.weights == sol.solved_weights and sol.weights[2] > 0.99  # the same tuple, to the bit


def test_a_refused_solve_keeps_the_weights_the_planner_uses():
    learner = WeightLearner(PAPER.model_copy(update={"smoothing_time_s": 2.0}), threaded=False)  # off by default
    for f in _deviation_frames(5):
        good = learner.submit(f)
    # costs of 1e308 overflow β · ŵ · J: the solve is refused (non-finite)
    bad = WeightFrame.build(10 * S, np.full((2, 4), 1e308), [2.0, 1.0])
    refused = learner.submit(bad)
    assert not refused.ok and refused.solved_weights is None
    assert refused.weights == good.weights  # the low-passed ones, not the last window's own solution
    assert learner.latest() is good and good.weights != good.solved_weights


def test_a_solution_counts_for_its_confidence_times_the_time_it_spans():
    lp = WeightLowPass(2.0, BASE_ROW)
    lp.update(BASE_ROW, 0, 0)  # the clock starts at 0 s
    # Σw = 50 against S = 200: c = 50 / 250 = 0.2, so 1 s counts as 0.2 s: gain 1 − e^(−0.2/2) = 0.0952
    w = lp.update(DEVIATION_ONLY, S, 0, confidence=50.0 / (50.0 + 200.0))
    assert w[2] == pytest.approx(0.167 + (1.0 - math.exp(-0.1)) * (1.0 - 0.167), abs=1e-12)  # 0.2463
    # c is clipped to [0, 1]: c = 0 moves nothing, c > 1 counts as 1
    assert lp.update(BASE_ROW, 2 * S, 0, confidence=0.0) == w
    full = lp.update(DEVIATION_ONLY, 3 * S, 0, confidence=7.0)
    assert full[2] == pytest.approx(w[2] + (1.0 - math.exp(-0.5)) * (1.0 - w[2]), abs=1e-12)


def test_the_learner_weighs_each_solution_by_its_fitted_scale():
    # the likelihood fits the scale: frames that tell the candidates apart sharply give a large Σw
    config = WeightConfig(smoothing_time_s=2.0, smoothing_confidence_scale=200.0, min_scale=0.0)
    learner = WeightLearner(config, threaded=False)
    plain = WeightLearner(config.model_copy(update={"smoothing_confidence_scale": 0.0}), threaded=False)
    for f in _deviation_frames(10):
        sol, unweighted = learner.submit(f), plain.submit(f)
    assert sol.ok and unweighted.ok and sol.solved_weights == unweighted.solved_weights  # the same solves
    c = sol.scale / (sol.scale + 200.0)
    assert 0.0 < c < 1.0
    # with c < 1 every solution moved the published weights less from the base row's w_Γ = 0.167
    assert 0.167 < sol.weights[2] < unweighted.weights[2]


def test_a_rise_follows_its_own_time_constant_and_a_fall_the_low_pass():
    lp = WeightLowPass(2.0, BASE_ROW, rise_time_constant_s=0.5)
    lp.update(BASE_ROW, 0, 0)  # the clock starts at 0 s
    w = np.array(lp.update(DEVIATION_ONLY, S // 10, 0))  # 0.1 s later
    # w_Γ rises with τ_rise = 0.5 s: 0.167 + (1 − e^−0.2) · 0.833 = 0.3180; the others fall with τ = 2 s:
    # w_h 0.184 · e^−0.05 = 0.1750, w_r 0.377 · e^−0.05 = 0.3586, w_s 0.272 · e^−0.05 = 0.2587 — then all
    # over their sum 1.1104 (the envelope is a direction again)
    rise, fall = 1.0 - math.exp(-0.2), math.exp(-0.05)
    raw = np.array([0.184 * fall, 0.377 * fall, 0.167 + rise * 0.833, 0.272 * fall])
    np.testing.assert_allclose(w, raw / raw.sum(), atol=1e-12)
    assert raw.sum() == pytest.approx(1.1104, abs=1e-4)
    # a rise of 0 takes a raised weight at once: w_Γ = 1 before normalising, the rest decayed
    instant = WeightLowPass(2.0, BASE_ROW, rise_time_constant_s=0.0)
    instant.update(BASE_ROW, 0, 0)
    w0 = np.array(instant.update(DEVIATION_ONLY, S // 10, 0))
    raw0 = np.array([0.184 * fall, 0.377 * fall, 1.0, 0.272 * fall])
    np.testing.assert_allclose(w0, raw0 / raw0.sum(), atol=1e-12)
    # unset (None) it is τ itself: the plain low-pass, to the bit
    plain, same = WeightLowPass(2.0, BASE_ROW), WeightLowPass(2.0, BASE_ROW, rise_time_constant_s=2.0)
    for lpx in (plain, same):
        lpx.update(BASE_ROW, 0, 0)
    assert plain.update(DEVIATION_ONLY, S // 10, 0) == same.update(DEVIATION_ONLY, S // 10, 0)
    with pytest.raises(ValueError, match="rise time constant"):
        WeightLowPass(2.0, BASE_ROW, rise_time_constant_s=-0.1)
    # the learner builds its low-pass from [planner.learner] smoothing_rise_time_s
    learner = WeightLearner(WeightConfig(smoothing_time_s=2.0, smoothing_rise_time_s=0.5), threaded=False)
    assert learner.low_pass.rise_time_constant_s == 0.5 and learner.low_pass.time_constant_s == 2.0
