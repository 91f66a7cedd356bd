"""The likelihood objective: eq. 19's selection probabilities fitted to the candidates near the prediction.

The paper's eq. 18 scores a frame by the expected distance L_i = Σ_k P_ik d_ik (mixture_loss.py). This
objective keeps eq. 15 (f = w·J) and eq. 19 (P = softmax(−f)) and the window of eqs. 20–21, and replaces
eq. 18 by the cross-entropy of P against a target that the prediction puts on the candidates:

    q_ik = softmax(−d_ik / σ)_k        (σ = 0: all of it on the nearest candidate, ties shared)
    L_i  = −Σ_k q_ik log P_ik          (nats),     objective = (1/N) Σ_i L_i
    ∂L_i/∂w = Σ_k (q_ik − P_ik) J_ik   (E_q[J] − E_P[J])

It is the maximum-likelihood fit of a Boltzmann chooser (P) to the choices the prediction reveals (q), so it
is convex in w: log-sum-exp of linear functions minus a linear function. Over the box 0 ≤ w ≤ w_max, L-BFGS-B
finds its one minimum from any start, and the scale Σw (the inverse temperature) is fitted with the
direction instead of fixed — what makes the choices as sharp as the prediction says they are. Eq. 18's
expected distance is not convex in w: its minimisers sit on faces and vertices of the simplex
(docs/weights.md), and with β fixed a cost whose differences across candidates are
small can only move P by a large weight.

A cost that no frame of the window tells apart (equal on every candidate) does not enter the objective, so
its weight stays where the solve started (the last solution, or the initial direction at scale β): the
minimum is a line, not a point, along it (tests/weights/test_likelihood_loss.py). An L2 penalty on w would
pull such weights to 0 — a cost only some windows tell apart would lose its weight in the others — so
there is none.
"""

from __future__ import annotations

import numpy as np

from planning.weights.weight_frame import PackedFrames


def target_probabilities(frames: PackedFrames, spread_m: float) -> np.ndarray:
    """q (N, M): softmax(−d/σ) over each frame's candidates (0 on padding); σ = 0: the nearest candidate(s)."""
    d = np.where(frames.valid, frames.distances_m, np.inf)
    nearest = d.min(axis=1, keepdims=True)
    if spread_m > 0.0:
        q = np.where(frames.valid, np.exp(-(d - nearest) / spread_m), 0.0)
    else:
        q = (d == nearest).astype(np.float64)
    return q / q.sum(axis=1, keepdims=True)


def target_costs(frames: PackedFrames, target: np.ndarray) -> np.ndarray:
    """E_q[J] (N, 4): each frame's costs averaged under its target q (computed once per solve)."""
    return np.einsum("nm,nmj->nj", target, frames.costs)


def likelihood_loss(w: np.ndarray, frames: PackedFrames, expected_target_costs: np.ndarray) -> tuple[float, np.ndarray]:
    """(mean cross-entropy H(q, P) in nats, gradient (4,)) at weights ``w`` (4,), given E_q[J] (N, 4).

    With log P_k = −w·J_k − log Σ_l exp(−w·J_l): H(q, P) = w·E_q[J] + log Σ_k exp(−w·J_k) — the target's
    energy plus the log partition function — so one product w·J per evaluation, as eq. 18's."""
    w = np.asarray(w, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow gives a NaN loss: the solver refuses it
        z = frames.padding - (frames.rows @ w).reshape(frames.distances_m.shape)  # −f_ik
        top = z.max(axis=1, keepdims=True)
        e = np.exp(z - top)
        total = e.sum(axis=1, keepdims=True)
        loss_i = expected_target_costs @ w + (top + np.log(total))[:, 0]
        expected_costs = (e / total).reshape(-1) @ frames.rows  # Σ_i E_P[J]_i in one product
        grad = (expected_target_costs.sum(axis=0) - expected_costs) / len(loss_i)
    return float(loss_i.mean()), grad

