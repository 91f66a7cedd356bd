"""The weights the planner plans with: a first-order low-pass of the learner's solutions (beyond eq. 21).

Each solve of eq. 21 (weight_solver.py) explains a window of N frames — about one second, two or three
of the human's decisions — and its minimiser sits on a face or a vertex of the simplex more often than
not (the softmax puts the probability on the nearest candidates best by letting one cost decide). Used
as they come, the weights swung between vertices within seconds in the closed loop (long_curve, 5 s
means: (0.08, 0, 0.92, 0) at 0–5 s, (0.54, 0.27, 0.06, 0.14) at 10–15 s, (0, 0, 0.01, 0.99) at
25–30 s).
The paper's second layer (eqs. 20–21) is there because "single-time solutions might exhibit randomness
or overfitting"; this carries the same idea across windows:

    ŵ ← ŵ + (1 − exp(−Δt / τ)) · (ŵ_solved − ŵ)

Δt the time between the newest frames of this solution and the last (for the first solution: the span
of its window), τ = WeightConfig.smoothing_time_s — 0 by default: each solution as it comes, the paper
literally. A low-pass selects better offline but rides rougher on the vehicle, whose gain comes from weights
that swing within a second (docs/weights.md).
A convex combination of directions is a direction (sum 1, every component ≥ 0). It starts from the
configured initial weights. Δt from the stamps, not a count of solves, so the onboard thread — which
skips windows while a solve runs — and an inline replay give one time constant.
"""

from __future__ import annotations

import math

import numpy as np


class WeightLowPass:
    def __init__(self, time_constant_s: float, initial_weights, rise_time_constant_s: float | None = None):
        """``rise_time_constant_s`` (WeightConfig.smoothing_rise_time_s; None: τ): the time constant of a
        component the new solution raises, while one it lowers decays with τ — an attack / release
        envelope of each weight, normalised to a direction again; 0: a rise is taken at once."""
        if not time_constant_s >= 0.0:
            raise ValueError(f"the low-pass time constant must be >= 0 s, got {time_constant_s}")
        w = np.asarray(initial_weights, dtype=np.float64)
        if w.shape != (4,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not w.sum() > 0:
            raise ValueError(f"initial weights must be 4 finite values >= 0 with a positive sum, got {initial_weights}")
        self.time_constant_s = float(time_constant_s)
        self.rise_time_constant_s = self.time_constant_s if rise_time_constant_s is None else float(rise_time_constant_s)
        if not self.rise_time_constant_s >= 0.0:
            raise ValueError(f"the low-pass rise time constant must be >= 0 s, got {rise_time_constant_s}")
        self.weights = w / w.sum()
        self._stamp_ns: int | None = None

    def gain(self, dt_s: float, time_constant_s: float | None = None) -> float:
        """The share of the new solution taken after ``dt_s`` seconds: 1 − exp(−Δt/τ) (1 for τ = 0)."""
        tau = self.time_constant_s if time_constant_s is None else time_constant_s
        if tau == 0.0:
            return 1.0
        return 1.0 - math.exp(-max(dt_s, 0.0) / tau)

    def update(self, solved_weights, stamp_ns: int, window_start_ns: int,
               confidence: float = 1.0) -> tuple[float, float, float, float]:
        """Fold in a good solution whose newest frame is ``stamp_ns`` (its oldest ``window_start_ns``) and
        return the weights the planner uses from now on. ``confidence`` in [0, 1] scales the time it counts
        for: the gain is 1 − exp(−c Δt/τ)."""
        solved = np.asarray(solved_weights, dtype=np.float64)
        start = self._stamp_ns if self._stamp_ns is not None else window_start_ns
        dt_s = (int(stamp_ns) - int(start)) * 1e-9 * min(max(confidence, 0.0), 1.0)
        a = self.gain(dt_s)
        if a == 1.0:  # τ = 0: the solution itself, to the bit
            self.weights = solved.copy()
        else:
            if self.rise_time_constant_s != self.time_constant_s:  # an attack / release envelope
                a = np.where(solved > self.weights, self.gain(dt_s, self.rise_time_constant_s), a)
            w = self.weights + a * (solved - self.weights)
            self.weights = w / w.sum()  # exactly a direction again (rounding)
        self._stamp_ns = int(stamp_ns)
        return tuple(float(x) for x in self.weights)
