"""How sure a difference between two predictors is on one test set: the mean paired difference of a
per-sample error (an ablation's ADE minus the full model's, on the same samples) with a bootstrap
interval over blocks of consecutive samples.

Neighbouring samples of a run share most of their 6 s future and all but one of their map stacks, so
they are not independent: resampling single samples would give far too narrow an interval. Blocks of
``block`` consecutive samples within a run (60 ≈ the 6 s horizon at the datasets' ~9 samples/s) are
resampled instead, by scipy's bootstrap over the blocks' (error sum, sample count) pairs, whose
statistic Σ sums / Σ counts is the plain mean over the samples drawn. This measures the test set's
sampling noise only; a second training seed would add the training's.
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
    res = bootstrap((sums, counts), lambda s, c, axis=-1: s.sum(axis=axis) / c.sum(axis=axis), paired=True,
                    vectorized=True, n_resamples=resamples, confidence_level=confidence, method="percentile",
                    random_state=np.random.default_rng(seed))
    ci = res.confidence_interval
    return PairedDifference(mean, float(ci.low), float(ci.high))
