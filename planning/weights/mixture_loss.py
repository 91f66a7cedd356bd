"""The two-layer mixture-of-experts objective of paper §4.2 and its gradient.

f_ik = w · J_ik (eq. 15, w not normalised: its magnitude is the softmax's inverse temperature, docs/design.md §2),
P_ik = softmax(−f_i)_k (eq. 19), L_i = Σ_k P_ik · d_ik (eq. 18), objective = (1/N) Σ_i L_i (eqs. 20–21;
the paper sums — dividing by N keeps the minimiser and makes the value a distance in metres for any N).
Gradient: ∂L_i/∂w = −Σ_k P_ik (d_ik − L_i) J_ik (the covariance of d and J under P, negated).
"""

from __future__ import annotations

import numpy as np

from planning.weights.weight_frame import PackedFrames


def mixture_loss(w: np.ndarray, frames: PackedFrames) -> tuple[float, np.ndarray]:
    """(objective in metres, gradient (4,)) at weights ``w`` (4,)."""
    d = frames.distances_m
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow gives a NaN loss: the solver refuses it
        return _loss(w, frames, d)


def _loss(w, frames: PackedFrames, d: np.ndarray) -> tuple[float, np.ndarray]:
    z = frames.padding - (frames.rows @ np.asarray(w, dtype=np.float64)).reshape(d.shape)  # −f_ik, (N, M)
    z -= z.max(axis=1, keepdims=True)  # stable softmax: the best candidate of each frame at exp(0)
    e = np.exp(z)
    total = e.sum(axis=1)
    loss_i = (e * d).sum(axis=1) / total  # L_i = Σ_k P_ik d_ik, P = e / Σe
    grad = -((e * (d - loss_i[:, None]) / total[:, None]).reshape(-1) @ frames.rows) / len(loss_i)
    return float(loss_i.mean()), grad


def selection_probabilities(w: np.ndarray, costs: np.ndarray) -> np.ndarray:
    """P(Γ_k) = softmax(−w·J_k) (eq. 19) of one frame's candidates (m, 4)."""
    z = -(np.asarray(costs, dtype=np.float64) @ np.asarray(w, dtype=np.float64))
    e = np.exp(z - z.max())
    return e / e.sum()
