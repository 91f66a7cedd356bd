"""L-BFGS-B on the mixture-of-experts objective (paper eq. 21: "we employ the L-BFGS algorithm"),
bounded to 0 ≤ w_j ≤ max_weight (DESIGN §2: the weights are costs' multipliers, never negative), started
from the last good solution (warm start; consecutive windows share N − 1 frames) and from the configured
start, the lower end kept.

A solve that does not give finite weights, that ends worse than its start, or whose Σw falls below
``min_scale`` (no preference left: every candidate equally likely) is *refused*: the solution says why
and the solver keeps the last good weights — the planner never sees a bad one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize
from threadpoolctl import ThreadpoolController

from planning.weights.mixture_loss import mixture_loss
from planning.weights.weight_config import WeightConfig
from planning.weights.weight_frame import PackedFrames, WeightFrame


@lru_cache(maxsize=1)
def _blas() -> ThreadpoolController:
    return ThreadpoolController()


@dataclass(frozen=True)
class WeightSolution:
    ok: bool
    weights: tuple[float, float, float, float]  # w / Σw: what the planner uses (the last good ones if not ok)
    scale: float  # Σw: the inverse temperature of the softmax
    loss_m: float  # objective at the solution (mean over frames of Σ_k P d), metres
    start_loss_m: float  # … at the start point
    iterations: int
    evaluations: int
    solve_ms: float
    frames: int
    candidates: int  # Σ m over the frames
    stamp_ns: int  # the newest frame's
    reason: str = ""  # why a solve was refused


class WeightSolver:
    def __init__(self, config: WeightConfig = WeightConfig()):
        self.config = config
        w0 = np.asarray(config.initial_weights, dtype=np.float64)
        self._cold = w0 / w0.sum() * config.initial_scale
        self._w = self._cold.copy()  # the warm start of the next solve: the last good solution
        self.last_good: WeightSolution | None = None
        self.failures = 0

    @property
    def current(self) -> np.ndarray:
        """The weights (not normalised) the next solve starts from."""
        return self._w.copy()

    def solve(self, frames: list[WeightFrame]) -> WeightSolution:
        """One solve over ``frames`` from the last solution (warm start) and, where that does not move,
        from the configured start (cold), the lower end kept: a warm start whose Σw has grown large
        saturates the softmax (every P ≈ 0 or 1, no gradient) and would never leave it when the terrain
        changes."""
        c = self.config
        t0 = time.perf_counter()
        packed = PackedFrames.of(frames)
        warm = np.clip(self._w, 0.0, c.max_weight)
        start_loss, _ = mixture_loss(warm, packed)
        # One BLAS thread: L-BFGS-B's products are of 4 variables, and OpenBLAS's pool wakes and spins on
        # them — measured on a busy 2-core machine: 3.7 ms p50 / 168 ms p99 per solve with the pool,
        # 1.6 / 6.7 ms without (bench/bench_weights.py).
        with _blas().limit(limits=1, user_api="blas"):
            best = self._minimise(warm, packed)
            if best[2] == 0:  # the warm start did not move (no gradient there): try the cold start too
                cold = self._minimise(self._cold, packed)
                if np.isfinite(cold[1]) and not cold[1] >= best[1]:
                    best = cold
        w, loss, nit, nfev, reason = best
        if not reason:
            if not (np.all(np.isfinite(w)) and np.isfinite(loss)):
                reason = "non-finite solution"
            elif loss > start_loss + 1e-9:
                reason = f"ended worse than it started ({loss:.6f} m > {start_loss:.6f} m)"
            elif w.sum() < c.min_scale:
                reason = f"no preference left (Σw = {w.sum():.2e} < {c.min_scale:g}): every candidate equally likely"
        ms = (time.perf_counter() - t0) * 1e3
        m = int(sum(len(f) for f in frames))
        stamp = int(frames[-1].stamp_ns)
        if reason:
            self.failures += 1
            good = self.last_good
            weights = good.weights if good is not None else tuple(float(x) for x in self._w / self._w.sum())
            return WeightSolution(False, weights, float(self._w.sum()), loss, start_loss, nit, nfev, ms, len(frames),
                                  m, stamp, reason)
        self._w = w
        sol = WeightSolution(True, tuple(float(x) for x in w / w.sum()), float(w.sum()), loss, start_loss, nit, nfev,
                             ms, len(frames), m, stamp)
        self.last_good = sol
        return sol

    def _minimise(self, start: np.ndarray, packed: PackedFrames):
        c = self.config
        try:
            res = minimize(mixture_loss, start, args=(packed,), jac=True, method="L-BFGS-B",
                           bounds=[(0.0, c.max_weight)] * 4,
                           options={"maxiter": c.max_iterations, "gtol": c.gradient_tolerance})
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            return np.full(4, np.nan), np.nan, 0, 0, f"L-BFGS-B failed: {type(exc).__name__}: {exc}"
        return np.asarray(res.x, dtype=np.float64), float(res.fun), int(res.nit), int(res.nfev), ""
