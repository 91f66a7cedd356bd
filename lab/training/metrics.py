"""ADE / FDE (paper §5.2): the mean distance between predicted and true points over the whole 6 s
(average displacement error) and at its last point (final displacement error), in metres."""

from __future__ import annotations

import numpy as np


def displacement_errors(predicted: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sample (ADE, FDE) of (N, H, 2) predictions against (N, H, 2) true points."""
    predicted, truth = np.asarray(predicted, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    if predicted.shape != truth.shape or predicted.ndim != 3 or predicted.shape[-1] != 2:
        raise ValueError(f"predictions {predicted.shape} and truth {truth.shape} must both be (N, H, 2)")
    d = np.linalg.norm(predicted - truth, axis=-1)
    return d.mean(axis=1), d[:, -1]


def ade_fde(predicted: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(ADE, FDE) over all samples, m."""
    ade, fde = displacement_errors(predicted, truth)
    return float(ade.mean()), float(fde.mean())
