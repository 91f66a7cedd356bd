"""L-BFGS-B on the window's objective (paper eq. 21: "we employ the L-BFGS algorithm").

``expected_distance`` (eq. 18, the paper's; mixture_loss.py): the weights are solved as a direction:
w = β v / Σv with 0 ≤ v_j ≤ 1 (L-BFGS-B's bounds; docs/design.md §2: weights are multipliers of costs, never
negative) and β the fixed inverse temperature of the softmax (WeightConfig.inverse_temperature: why the
scale is not left free there is written there). Gradient by the chain rule: ∂L/∂v = β/Σv · (g − (g·ŵ)),
g = ∂L/∂w. ``likelihood`` (likelihood_loss.py): w itself, 0 ≤ w_j ≤ max_weight — the objective is convex
and bounded below by q's entropy, so the scale Σw is solved with the direction. Either way the planner
uses ŵ = w / Σw, through the learner's low-pass (off by default: weight_low_pass.py), and ``loss_m`` is
eq. 18's expected distance at the solution (metres, for both objectives); ``objective_value`` is what
was minimised (metres or nats).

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

from planning.weights.likelihood_loss import likelihood_loss, target_costs, target_probabilities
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
    objective: str = "expected_distance"  # WeightConfig.objective
    objective_value: float = float("nan")  # what the solve minimised at the solution (metres or nats)
    start_objective_value: float = float("nan")  # … at the warm start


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
        self._likelihood = config.objective == "likelihood"
        if self._likelihood:  # w itself: the initial direction at the scale β
            self._cold = w0 / w0.sum() * min(config.inverse_temperature, config.max_weight)
            self._upper = config.max_weight
        else:
            self._cold = w0 / w0.max()  # a direction within the bounds 0 ≤ v ≤ 1
            self._upper = 1.0
        self._x = self._cold.copy()  # the warm start of the next solve: the last good solution
        self.last_good: WeightSolution | None = None
        self.failures = 0

    @property
    def current(self) -> np.ndarray:
        """The direction ŵ (sum 1) the next solve starts from."""
        return self._x / self._x.sum()

    @property
    def warm_start(self) -> np.ndarray:
        """The variables the next solve starts from (eq. 18: the direction v; likelihood: w), within bounds."""
        return np.clip(self._x, 0.0, self._upper)

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(0.0, self._upper)] * 4

    def objective_of(self, packed: PackedFrames):
        """(x ↦ (value, gradient), x ↦ (w, Σw)): the objective over the solver's variables, and their weights."""
        c = self.config
        if self._likelihood:
            expected = target_costs(packed, target_probabilities(packed, c.target_spread_m))
            return (lambda x: likelihood_loss(x, packed, expected)), (lambda x: (x, float(x.sum())))
        beta = c.inverse_temperature
        return (lambda v: _direction_loss(v, packed, beta)), (lambda v: (beta * v / v.sum(), beta))

    def solve(self, frames: list[WeightFrame]) -> WeightSolution:
        c = self.config
        t0 = time.perf_counter()
        packed = PackedFrames.of(frames)
        fun, weights_of = self.objective_of(packed)
        warm = self.warm_start
        start_value, _ = fun(warm)
        # One BLAS thread: L-BFGS-B's products are of 4 variables, and OpenBLAS's pool wakes and spins on
        # them, which costs a busy machine far more than the products (bench/bench_weights.py).
        with _blas().limit(limits=1, user_api="blas"):
            best = self._minimise(fun, warm)
            if best[2] == 0:  # the warm start did not move (no gradient there): try the cold start too
                cold = self._minimise(fun, self._cold)
                if np.isfinite(cold[1]) and not cold[1] >= best[1]:
                    best = cold
        x, value, nit, nfev, reason = best
        likelihood = self._likelihood
        unit = "nats" if likelihood else "m"
        if not reason:
            if not (np.all(np.isfinite(x)) and np.isfinite(value)) or x.sum() < MIN_DIRECTION_SUM:
                reason = "non-finite solution or no direction left"
            elif value > start_value + 1e-9:
                reason = f"ended worse than it started ({value:.6f} {unit} > {start_value:.6f} {unit})"
            elif likelihood and x.sum() < c.min_scale:
                reason = (f"not confident: the fitted scale Σw = {x.sum():.3g} is below min_scale {c.min_scale:g} "
                          f"(the costs do not explain where the prediction goes)")
        if reason:  # the scale a refused likelihood solve reached stays on record (min_scale reads it)
            reached = float(x.sum()) if np.all(np.isfinite(x)) else float("nan")
            w, scale = None, reached if likelihood else c.inverse_temperature
        else:
            w, scale = weights_of(x)
        if not likelihood:
            loss_m, start_loss_m = value, start_value  # the objective is eq. 18's distance itself
        elif w is not None:
            loss_m, start_loss_m = mixture_loss(w, packed)[0], mixture_loss(warm, packed)[0]  # eq. 18 at w
        else:
            loss_m = start_loss_m = float("nan")
        ms = (time.perf_counter() - t0) * 1e3
        m = int(sum(len(f) for f in frames))
        stamp = int(frames[-1].stamp_ns)
        if reason:
            self.failures += 1
            good = self.last_good
            kept = good.weights if good is not None else tuple(float(v) for v in self.current)
            return WeightSolution(False, kept, scale, loss_m, start_loss_m, nit, nfev, ms, len(frames), m, stamp,
                                  reason, objective=c.objective, objective_value=value, start_objective_value=start_value)
        # the next warm start; eq. 18's direction kept well inside its bounds 0 ≤ v ≤ 1
        self._x = x.copy() if likelihood else x / x.max()
        solved = tuple(float(v) for v in w / w.sum())
        sol = WeightSolution(True, solved, scale, loss_m, start_loss_m, nit, nfev, ms, len(frames), m, stamp,
                             solved_weights=solved, objective=c.objective, objective_value=value,
                             start_objective_value=start_value)
        self.last_good = sol
        return sol

    def _minimise(self, fun, start: np.ndarray):
        c = self.config
        try:
            res = minimize(fun, start, jac=True, method="L-BFGS-B", bounds=self.bounds,
                           options={"maxiter": c.max_iterations, "gtol": c.gradient_tolerance})
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            return np.full(4, np.nan), np.nan, 0, 0, f"L-BFGS-B failed: {type(exc).__name__}: {exc}"
        return np.asarray(res.x, dtype=np.float64), float(res.fun), int(res.nit), int(res.nfev), ""


REFUSAL_CAUSES = ("not confident", "ended worse", "no direction", "optimiser failed")


def refusal_cause(reason: str) -> str:
    """The cause of a refused solve, from its reason (one of REFUSAL_CAUSES): its Σw below min_scale (the
    costs do not explain the prediction), an end worse than its warm start, a non-finite end or no
    direction left, or L-BFGS-B itself failing."""
    if reason.startswith("not confident"):
        return "not confident"
    if reason.startswith("ended worse"):
        return "ended worse"
    if reason.startswith("non-finite"):
        return "no direction"
    return "optimiser failed"

