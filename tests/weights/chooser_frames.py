"""Weight frames of a known chooser: each frame's prediction is the candidate that weights ``W_TRUE`` select
(argmin w·J), so a solve that recovers the weights can be checked against them, and the cosine it is graded
by. Used by tests/weights/test_weight_solver.py (eq. 21 with eq. 18's expected distance) and
tests/weights/test_likelihood_loss.py (the likelihood objective), which solve the same frames."""

from __future__ import annotations

import numpy as np

from planning.weights import WeightFrame

W_TRUE = np.array([0.1, 0.7, 0.1, 0.1])


def chooser_frames(n=10, m=400, seed=0, w=W_TRUE, start_ns=0):
    """Frames whose prediction is the candidate a chooser with weights ``w`` takes (argmin w·J), each
    candidate as far from it as its costs are (d = 3 · ‖J_k − J_k*‖)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        j = rng.random((m, 4))
        k = np.argmin(j @ w)
        out.append(WeightFrame.build(start_ns + i * 100_000_000, j, 3.0 * np.linalg.norm(j - j[k], axis=1)))
    return out


def cosine(a, b):
    return float(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b))
