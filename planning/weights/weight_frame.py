"""One frame of the weight learner: the m candidates' normalised costs J (m × 4) and their distances to
the frame's predicted human-like trajectory, d(Γ_k, Γ̃_pre) (eq. 16) — all eq. 21 needs of frame i.

A frame is made where the planner made its candidates (planning/weights/plan_frames.py); the learner
only ever sees these arrays, so a recorded frame replays exactly."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WeightFrame:
    stamp_ns: int
    costs: np.ndarray  # (m, 4) normalised (J_h, J_r, J_Γ, J_s), all finite
    distances_m: np.ndarray  # (m,) d(Γ_k, Γ̃_pre), finite
    dropped: int = 0  # candidates left out: a non-finite cost or distance (filtered out, rejected)

    @classmethod
    def build(cls, stamp_ns: int, costs, distances_m) -> "WeightFrame":
        """The frame of the candidates whose four costs and distance are finite; ValueError where the
        shapes disagree or fewer than two candidates are left (one candidate says nothing about w)."""
        c = np.asarray(costs, dtype=np.float64)
        d = np.asarray(distances_m, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 4 or d.shape != (c.shape[0],):
            raise ValueError(f"a weight frame needs costs (m, 4) and distances (m,), got {c.shape} and {d.shape}")
        keep = np.all(np.isfinite(c), axis=1) & np.isfinite(d)
        if np.count_nonzero(keep) < 2:
            raise ValueError(f"a weight frame needs at least 2 candidates with finite costs and distance, "
                             f"{int(np.count_nonzero(keep))} of {len(d)} have them")
        return cls(int(stamp_ns), c[keep], d[keep], int(len(d) - np.count_nonzero(keep)))

    def __len__(self) -> int:
        return len(self.distances_m)


@dataclass(frozen=True)
class PackedFrames:
    """N frames padded to the largest m, for one vectorised evaluation of eq. 21 per L-BFGS iteration."""

    costs: np.ndarray  # (N, M, 4), padding 0
    distances_m: np.ndarray  # (N, M), padding 0
    valid: np.ndarray  # (N, M) bool
    rows: np.ndarray  # (N · M, 4) the costs as one matrix (a view): f = rows @ w in one product
    padding: np.ndarray  # (N, M) 0 for a candidate, −inf for padding: added to −f, exp gives 0 there

    @classmethod
    def of(cls, frames: list[WeightFrame]) -> "PackedFrames":
        if not frames:
            raise ValueError("no frames to solve over")
        m = max(len(f) for f in frames)
        costs = np.zeros((len(frames), m, 4))
        dist = np.zeros((len(frames), m))
        valid = np.zeros((len(frames), m), dtype=bool)
        for i, f in enumerate(frames):
            costs[i, :len(f)] = f.costs
            dist[i, :len(f)] = f.distances_m
            valid[i, :len(f)] = True
        return cls(costs, dist, valid, costs.reshape(-1, 4), np.where(valid, 0.0, -np.inf))
