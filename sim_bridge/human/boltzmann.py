"""Boltzmann-rational choice: P(path k) = exp(−f_k / T) / Σ_j exp(−f_j / T), sampled with a seeded generator.

T → 0 is the perfectly rational driver (always the least-cost path); larger T picks worse paths more
often, as people do. Non-finite costs have probability 0; if every cost is non-finite, the call fails.
"""

from __future__ import annotations

import numpy as np


def choice_probabilities(costs: np.ndarray, temperature: float) -> np.ndarray:
    f = np.asarray(costs, dtype=np.float64)
    if not temperature > 0:
        raise ValueError(f"temperature must be > 0, got {temperature}")
    finite = np.isfinite(f)
    if not finite.any():
        raise ValueError("no path has a finite cost")
    logits = np.where(finite, -(f - f[finite].min()) / temperature, -np.inf)
    p = np.exp(logits)
    return p / p.sum()


def boltzmann_choice(costs: np.ndarray, temperature: float, rng: np.random.Generator) -> tuple[int, float]:
    """(the chosen index, its probability)."""
    p = choice_probabilities(costs, temperature)
    k = int(rng.choice(len(p), p=p))
    return k, float(p[k])
