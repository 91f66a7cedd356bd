"""A kinematic stand-in for the primitive library: arcs with smoothly changing speed and curvature.

Not for driving — the vehicle uses the optimal-control library of planning/primitives (§4.3.1). This
one has the same fields (``states (P, N, 5)`` = [x, y, θ, v, κ] in each primitive's start frame,
``t_s``, ``start_bin``/``end_bin``, ``behaviour``, ``feasible``, the bins, ``for_bin``) so that the
clusters, costs and benchmarks can be exercised before and independently of it. Each primitive moves
from its start bin by (Δ speed bins, Δ curvature bins) with a smoothstep profile of v and κ, and is
integrated exactly enough for tests (θ' = vκ, x' = v cos θ, y' = v sin θ; trapezoid on 20 substeps
per sample).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MOVES = {"keep": (0, 0), "accelerate": (1, 0), "decelerate": (-1, 0), "turn_left": (0, 1), "turn_right": (0, -1)}


@dataclass(frozen=True)
class ArcLibrary:
    states: np.ndarray  # (P, N, 5)
    t_s: np.ndarray  # (N,)
    start_bin: np.ndarray  # (P, 2)
    end_bin: np.ndarray  # (P, 2)
    behaviour: np.ndarray  # (P,) str
    feasible: np.ndarray  # (P,) bool
    speed_bins_mps: np.ndarray
    curvature_bins_per_m: np.ndarray

    def for_bin(self, speed_idx: int, curvature_idx: int) -> np.ndarray:
        return np.flatnonzero((self.start_bin[:, 0] == speed_idx) & (self.start_bin[:, 1] == curvature_idx))


def arc_primitive(v0: float, v1: float, k0: float, k1: float, t_s: np.ndarray, substeps: int = 20) -> np.ndarray:
    """(N, 5) states from (0, 0, 0): v and κ move from (v0, k0) to (v1, k1) along a smoothstep."""
    fine = np.linspace(t_s[0], t_s[-1], (len(t_s) - 1) * substeps + 1)
    u = (fine - fine[0]) / (fine[-1] - fine[0])
    blend = u * u * (3.0 - 2.0 * u)
    v, k = v0 + (v1 - v0) * blend, k0 + (k1 - k0) * blend
    dt = np.diff(fine)
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] * k[1:] + v[:-1] * k[:-1]) * dt)])
    vx, vy = v * np.cos(theta), v * np.sin(theta)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * dt)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * dt)])
    return np.column_stack([x, y, theta, v, k])[::substeps]


def arc_library(speed_bins_mps=(0.0, 2.0, 4.0, 6.0, 8.0), curvature_bins_per_m=(-0.1, -0.05, 0.0, 0.05, 0.1),
                duration_s: float = 3.0, dt_s: float = 0.1, moves: dict[str, tuple[int, int]] = MOVES) -> ArcLibrary:
    """Every start bin × every move whose end bin exists."""
    vb, kb = np.asarray(speed_bins_mps, dtype=np.float64), np.asarray(curvature_bins_per_m, dtype=np.float64)
    t = np.round(np.arange(int(round(duration_s / dt_s)) + 1) * dt_s, 12)
    states, start, end, names = [], [], [], []
    for si in range(len(vb)):
        for ci in range(len(kb)):
            for name, (dv, dk) in moves.items():
                sj, cj = si + dv, ci + dk
                if not (0 <= sj < len(vb) and 0 <= cj < len(kb)):
                    continue
                states.append(arc_primitive(vb[si], vb[sj], kb[ci], kb[cj], t))
                start.append((si, ci))
                end.append((sj, cj))
                names.append(name)
    return ArcLibrary(np.stack(states), t, np.asarray(start), np.asarray(end), np.asarray(names),
                      np.ones(len(states), dtype=bool), vb, kb)
