"""How sure a difference between two predictors is on one test set: the mean paired difference of a
per-sample error (an ablation's ADE minus the full model's, on the same samples) with a bootstrap
interval over blocks of consecutive samples.

Neighbouring samples of a run share most of their 6 s future and all but one of their map stacks, so
they are not independent: resampling single samples would give far too narrow an interval. Blocks of
``block`` consecutive samples within a run (60 ≈ the 6 s horizon at the datasets' ~9 samples/s) are
resampled instead, by scipy's bootstrap over the blocks' (error sum, sample count) pairs, whose
statistic Σ sums / Σ counts is the plain mean over the samples drawn. This measures the test set's
sampling noise only; ``difference_over_seeds`` adds the training's where each method was trained with
more than one seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import bootstrap


@dataclass(frozen=True)
class PairedDifference:
    mean: float  # mean of a − b over the samples
    low: float   # the interval's bounds (NaN where the samples are one block)
    high: float


def block_sums(values: np.ndarray, runs: np.ndarray, block: int) -> tuple[np.ndarray, np.ndarray]:
    """(sum, count) of ``values`` per block of ``block`` consecutive samples of one run (in the given order)."""
    values, runs = np.asarray(values, dtype=np.float64), np.asarray(runs)
    if values.shape != runs.shape or values.ndim != 1:
        raise ValueError(f"values {values.shape} and runs {runs.shape} must be equal 1-d arrays")
    if block < 1:
        raise ValueError(f"block must be ≥ 1 sample, got {block}")
    start = np.r_[True, runs[1:] != runs[:-1]]
    position = np.arange(len(runs)) - np.maximum.accumulate(np.where(start, np.arange(len(runs)), 0))
    ids = np.cumsum(position % block == 0) - 1  # position 0 of a run in it: a new run starts a new block
    return np.bincount(ids, values), np.bincount(ids).astype(np.float64)


def paired_difference(a: np.ndarray, b: np.ndarray, runs: np.ndarray, block: int = 60, confidence: float = 0.95,
                      resamples: int = 2000, seed: int = 0) -> PairedDifference:
    """Mean of ``a − b`` (per-sample errors of two methods on the same samples, grouped by ``runs``) and its
    ``confidence`` percentile interval from ``resamples`` block-bootstrap draws (seeded)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"paired errors must have one shape, got {a.shape} and {b.shape}")
    sums, counts = block_sums(a - b, runs, block)
    mean = float(sums.sum() / counts.sum())
    if len(sums) < 2:  # one block: nothing to resample
        return PairedDifference(mean, float("nan"), float("nan"))
    if np.ptp(sums / counts) == 0:  # every block the same mean: every resample is it (scipy calls this degenerate)
        return PairedDifference(mean, mean, mean)
    res = bootstrap((sums, counts), lambda s, c, axis=-1: s.sum(axis=axis) / c.sum(axis=axis), paired=True,
                    vectorized=True, n_resamples=resamples, confidence_level=confidence, method="percentile",
                    random_state=np.random.default_rng(seed))
    ci = res.confidence_interval
    return PairedDifference(mean, float(ci.low), float(ci.high))


def difference_over_seeds(a: np.ndarray, b: np.ndarray, runs: np.ndarray, block: int = 60,
                          confidence: float = 0.95, resamples: int = 2000, seed: int = 0) -> PairedDifference:
    """Mean of ``a − b`` where each method was trained with several seeds: ``a`` (S_a, N) and ``b`` (S_b, N)
    hold each seed's per-sample errors on the same N samples. The estimate is the difference of the seed-
    averaged errors; its interval comes from a two-level bootstrap that draws, in every resample, each
    method's seeds with replacement (training noise) and the test set's blocks (its sampling noise), so a
    difference smaller than what one training to the next varies by is not called beyond the noise.

    With a single seed on each side it is ``paired_difference``. With few seeds the seed draw knows only
    the spread those seeds show (two seeds: three possible averages per method), so the interval is a lower
    bound on the training noise, not its measure."""
    a, b = np.atleast_2d(np.asarray(a, dtype=np.float64)), np.atleast_2d(np.asarray(b, dtype=np.float64))
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"paired errors must cover the same samples, got {a.shape[1]} and {b.shape[1]}")
    if len(a) == 1 and len(b) == 1:
        return paired_difference(a[0], b[0], runs, block, confidence, resamples, seed)
    counts = block_sums(a[0], runs, block)[1]                          # the same blocks for every seed
    sums_a = np.stack([block_sums(x, runs, block)[0] for x in a])      # (S_a, blocks)
    sums_b = np.stack([block_sums(x, runs, block)[0] for x in b])
    mean = float((sums_a.mean(axis=0) - sums_b.mean(axis=0)).sum() / counts.sum())
    if len(counts) < 2:
        return PairedDifference(mean, float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    draw_a = rng.multinomial(len(a), np.full(len(a), 1.0 / len(a)), size=resamples) / len(a)  # seed weights
    draw_b = rng.multinomial(len(b), np.full(len(b), 1.0 / len(b)), size=resamples) / len(b)
    blocks = rng.multinomial(len(counts), np.full(len(counts), 1.0 / len(counts)), size=resamples)
    diff = (draw_a @ sums_a - draw_b @ sums_b) * blocks                 # (resamples, blocks)
    stats = diff.sum(axis=1) / (blocks @ counts)
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(stats, [tail, 100.0 - tail])
    return PairedDifference(mean, float(low), float(high))


def mean_interval(values, confidence: float = 0.95, resamples: int = 4000, seed: int = 0) -> PairedDifference:
    """Mean of independent ``values`` (one per terrain draw, say) with its percentile bootstrap interval; NaN
    bounds for fewer than two, NaN throughout for none."""
    v = np.asarray(values, dtype=np.float64)
    if len(v) == 0:
        return PairedDifference(float("nan"), float("nan"), float("nan"))
    return paired_difference(v, np.zeros_like(v), np.arange(len(v)), block=1, confidence=confidence,
                             resamples=resamples, seed=seed)
