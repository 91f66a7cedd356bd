"""L-BFGS-B on the mixture-of-experts objective (paper eq. 21: "we employ the L-BFGS algorithm").

The weights are solved as a direction: w = β v / Σv with 0 ≤ v_j ≤ 1 (L-BFGS-B's bounds; DESIGN §2:
weights are multipliers of costs, never negative) and β the fixed inverse temperature of the softmax
(WeightConfig.inverse_temperature: why the scale is not left free is written there). The planner uses
ŵ = v / Σv, through the learner's low-pass (off by default: weight_low_pass.py). Gradient by the chain
rule: ∂L/∂v = β/Σv · (g − (g·ŵ)), g = ∂L/∂w (mixture_loss.py).

Starts: the last good solution (warm; consecutive windows share N − 1 frames) and, where that does not
move, the configured start (cold), the lower end kept. A solve that does not give a finite direction or
ends worse than its warm start is *refused*: the solution says why and the solver keeps the last good
weights — the planner never sees a bad one.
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

MIN_DIRECTION_SUM = 1e-9  # Σv below this: no direction left (all four at the lower bound)


@lru_cache(maxsize=1)
def _blas() -> ThreadpoolController:
    return ThreadpoolController()


@dataclass(frozen=True)
class WeightSolution:
    ok: bool
    weights: tuple[float, float, float, float]  # ŵ = w / Σw (the last good ones if not ok); the learner low-passes it
    scale: float  # Σw = β, the inverse temperature of the softmax
    loss_m: float  # objective at the solution (mean over frames of Σ_k P d), metres
    start_loss_m: float  # … at the warm start
    iterations: int
    evaluations: int
    solve_ms: float
    frames: int
    candidates: int  # Σ m over the frames
    stamp_ns: int  # the newest frame's
    reason: str = ""  # why a solve was refused
    solved_weights: tuple[float, float, float, float] | None = None  # this window's own minimiser (None: refused)


def _direction_loss(v: np.ndarray, packed: PackedFrames, beta: float) -> tuple[float, np.ndarray]:
    total = float(v.sum())
    if total < MIN_DIRECTION_SUM:
        return np.inf, np.zeros(4)
    u = v / total
    loss, g = mixture_loss(beta * u, packed)
    return loss, beta / total * (g - float(g @ u))


class WeightSolver:
    def __init__(self, config: WeightConfig = WeightConfig()):
        self.config = config
        w0 = np.asarray(config.initial_weights, dtype=np.float64)
        self._cold = w0 / w0.max()  # a direction within the bounds 0 ≤ v ≤ 1
        self._v = self._cold.copy()  # the warm start of the next solve: the last good solution
        self.last_good: WeightSolution | None = None
        self.failures = 0

    @property
    def current(self) -> np.ndarray:
        """The direction ŵ (sum 1) the next solve starts from."""
        return self._v / self._v.sum()

    def solve(self, frames: list[WeightFrame]) -> WeightSolution:
        c = self.config
        beta = c.inverse_temperature
        t0 = time.perf_counter()
        packed = PackedFrames.of(frames)
        warm = np.clip(self._v, 0.0, 1.0)
        start_loss, _ = _direction_loss(warm, packed, beta)
        # One BLAS thread: L-BFGS-B's products are of 4 variables, and OpenBLAS's pool wakes and spins on
        # them — measured on a busy 2-core machine: 3.7 ms p50 / 168 ms p99 per solve with the pool,
        # 1.6 / 6.7 ms without (bench/bench_weights.py).
        with _blas().limit(limits=1, user_api="blas"):
            best = self._minimise(warm, packed, beta)
            if best[2] == 0:  # the warm start did not move (no gradient there): try the cold start too
                cold = self._minimise(self._cold, packed, beta)
                if np.isfinite(cold[1]) and not cold[1] >= best[1]:
                    best = cold
        v, loss, nit, nfev, reason = best
        if not reason:
            if not (np.all(np.isfinite(v)) and np.isfinite(loss)) or v.sum() < MIN_DIRECTION_SUM:
                reason = "non-finite solution or no direction left"
            elif loss > start_loss + 1e-9:
                reason = f"ended worse than it started ({loss:.6f} m > {start_loss:.6f} m)"
        ms = (time.perf_counter() - t0) * 1e3
        m = int(sum(len(f) for f in frames))
        stamp = int(frames[-1].stamp_ns)
        if reason:
            self.failures += 1
            good = self.last_good
            weights = good.weights if good is not None else tuple(float(x) for x in self.current)
            return WeightSolution(False, weights, beta, loss, start_loss, nit, nfev, ms, len(frames), m, stamp, reason)
        self._v = v / v.max()  # keep the direction well inside the bounds for the next warm start
        solved = tuple(float(x) for x in v / v.sum())
        sol = WeightSolution(True, solved, beta, loss, start_loss, nit, nfev, ms, len(frames), m, stamp,
                             solved_weights=solved)
        self.last_good = sol
        return sol

    def _minimise(self, start: np.ndarray, packed: PackedFrames, beta: float):
        c = self.config
        try:
            res = minimize(_direction_loss, start, args=(packed, beta), jac=True, method="L-BFGS-B",
                           bounds=[(0.0, 1.0)] * 4, options={"maxiter": c.max_iterations, "gtol": c.gradient_tolerance})
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            return np.full(4, np.nan), np.nan, 0, 0, f"L-BFGS-B failed: {type(exc).__name__}: {exc}"
        return np.asarray(res.x, dtype=np.float64), float(res.fun), int(res.nit), int(res.nfev), ""
