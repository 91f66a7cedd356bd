"""The ablation's paired difference and its block-bootstrap interval (lab/evaluation/paired_difference.py)."""

from __future__ import annotations

import numpy as np
import pytest

from lab.evaluation.paired_difference import PairedDifference, block_sums, difference_over_seeds, paired_difference
from lab.evaluation.prediction_eval import check_targets


def test_blocks_are_consecutive_samples_of_one_run():
    runs = np.array([0, 0, 0, 0, 0, 1, 1, 1])
    values = np.arange(8.0)
    sums, counts = block_sums(values, runs, block=2)
    # run 0: [0, 1] [2, 3] [4]; run 1 starts a new block: [5, 6] [7]
    np.testing.assert_array_equal(counts, [2, 2, 1, 2, 1])
    np.testing.assert_array_equal(sums, [0 + 1, 2 + 3, 4, 5 + 6, 7])
    with pytest.raises(ValueError, match="block must be ≥ 1 sample, got 0"):
        block_sums(values, runs, block=0)
    with pytest.raises(ValueError, match=r"values \(8,\) and runs \(7,\) must be equal 1-d arrays"):
        block_sums(values, runs[:7], block=2)


def test_a_shift_is_found_with_an_interval_that_holds_it():
    rng = np.random.default_rng(0)
    runs = np.repeat(np.arange(20), 300)  # 20 runs × 300 samples = 6,000 samples, 100 blocks of 60
    b = rng.uniform(0.5, 1.5, runs.size)
    a = b + 0.05 + rng.normal(0.0, 0.1, runs.size)  # the ablation 5 cm worse, per-sample noise 10 cm
    d = paired_difference(a, b, runs)
    assert d.mean == pytest.approx(float(np.mean(a - b)))  # the point estimate is the plain mean
    # the standard error is 0.1 / √6000 = 0.0013 m: a 95 % interval about ±0.0026 m around 0.05
    assert 0.0 < d.low < 0.05 < d.high and d.high - d.low < 0.01
    same = paired_difference(b + rng.normal(0.0, 0.1, runs.size), b, runs)  # no shift
    assert same.low < 0.0 < same.high
    with pytest.raises(ValueError, match=r"paired errors must have one shape, got \(6000,\) and \(10,\)"):
        paired_difference(a, b[:10], runs)


def test_neighbouring_samples_that_err_together_widen_the_interval():
    # each block of 60 consecutive samples shares one offset (as neighbouring predictions share their
    # future): the information is in the 100 blocks, not the 6,000 samples — the block interval is
    # √60 ≈ 7.7 × wider than one that resamples single samples
    rng = np.random.default_rng(1)
    runs = np.repeat(np.arange(20), 300)
    diff = np.repeat(rng.normal(0.0, 0.1, 100), 60) + rng.normal(0.0, 0.01, runs.size)
    by_block = paired_difference(diff, np.zeros_like(diff), runs, block=60)
    by_sample = paired_difference(diff, np.zeros_like(diff), runs, block=1)
    assert (by_block.high - by_block.low) / (by_sample.high - by_sample.low) == pytest.approx(np.sqrt(60), rel=0.3)


def test_the_ablation_verdict_says_whether_the_difference_is_beyond_the_noise():
    rows = [{"method": "full", "scenario": "all", "ade_m": 0.60, "fde_m": 1.30, "ade_vs_lstm_only": 0.45,
             "fde_vs_lstm_only": 0.39},
            {"method": "without_elevation_m", "scenario": "all", "ade_m": 0.61, "fde_m": 1.31,
             "ade_minus_full_m": 0.01, "ade_minus_full_low_m": -0.004, "ade_minus_full_high_m": 0.024,
             "fde_minus_full_m": 0.01, "fde_minus_full_low_m": 0.002, "fde_minus_full_high_m": 0.018},
            {"method": "without_potential", "scenario": "all", "ade_m": 1.1, "fde_m": 2.6,
             "ade_minus_full_m": 0.5, "ade_minus_full_low_m": 0.4, "ade_minus_full_high_m": 0.6,
             "fde_minus_full_m": 1.3, "fde_minus_full_low_m": 1.1, "fde_minus_full_high_m": 1.5}]
    lines = check_targets(rows)
    # worse in both means, but the ADE interval (−0.004 … +0.024) holds 0
    assert lines[2].startswith("without_elevation_m: ADE 0.610 vs 0.600") and "worse than the full model" in lines[2]
    assert "ADE − full +0.010 (-0.004 … +0.024)" in lines[2]
    assert lines[2].endswith("not worse beyond the test set's noise")
    assert lines[3].endswith(": worse beyond the test set's noise")


def test_over_one_seed_each_it_is_the_paired_difference():
    rng = np.random.default_rng(2)
    runs = np.repeat(np.arange(10), 300)
    b = rng.uniform(0.5, 1.5, runs.size)
    a = b + 0.03 + rng.normal(0.0, 0.1, runs.size)
    assert difference_over_seeds(a[None], b[None], runs) == paired_difference(a, b, runs)
    with pytest.raises(ValueError, match="must cover the same samples, got 3000 and 10"):
        difference_over_seeds(np.stack([a, a]), b[None, :10], runs)


def test_seeds_that_disagree_widen_the_interval_to_their_spread():
    # the ablation trained twice: one seed 2 cm worse than the full model, the other 8 cm — on 6,000
    # samples whose test noise alone gives an interval of about ±0.003 m around the seeds' mean, 0.05
    rng = np.random.default_rng(3)
    runs = np.repeat(np.arange(20), 300)
    full = rng.uniform(0.5, 1.5, runs.size)
    ablation = np.stack([full + 0.02, full + 0.08]) + rng.normal(0.0, 0.1, (2, runs.size))
    d = difference_over_seeds(ablation, full[None], runs)
    assert d.mean == pytest.approx(float(np.mean(ablation.mean(axis=0) - full)))  # (0.02 + 0.08) / 2 ≈ 0.05
    test_only = paired_difference(ablation.mean(axis=0), full, runs)
    assert test_only.high - test_only.low < 0.01
    # drawing the two seeds with replacement gives the averages 0.02 (¼), 0.05 (½) and 0.08 (¼): the 2.5 %
    # and 97.5 % points fall on the single seeds, so the interval spans about 0.02 … 0.08
    assert d.low == pytest.approx(0.02, abs=0.006) and d.high == pytest.approx(0.08, abs=0.006)
    # a difference that one seed shows and the other reverses is not beyond the noise
    flip = np.stack([full + 0.04, full - 0.02]) + rng.normal(0.0, 0.1, (2, runs.size))
    d = difference_over_seeds(flip, full[None], runs)
    assert d.mean == pytest.approx(0.01, abs=0.003) and d.low < 0.0 < d.high


def test_the_same_difference_in_every_block_is_its_own_interval():
    # a − b = 0.25 on each of 4 single-sample blocks: every resample's mean is 0.25 (scipy calls the
    # distribution degenerate and gives no interval) → [0.25, 0.25], beyond 0
    a, b = np.array([1.25, 2.25, 3.25, 4.25]), np.array([1.0, 2.0, 3.0, 4.0])
    assert paired_difference(a, b, np.arange(4), block=1) == PairedDifference(0.25, 0.25, 0.25)
