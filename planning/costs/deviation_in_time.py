"""J_Γ against the reference trajectory in time (eqs. 12–13 with d_n and Δθ_n taken at the same time step):
the deviation cost of ``[planner] selection = "costs"`` (planning/hard_filters.py).

    J_Γ = Σ_{n=0}^{N_p} g(1 − n/N_p) · j_n / (N_p + 1)                 (12)
    j_n = w_d · ‖Γ_k(t_n) − Γ_ref(t_n)‖ + w_θ · |θ_k(t_n) − θ_ref(t_n)|   (13)

The paper measures j_n between the candidate and "the expected trajectory" without saying how the two are
matched. The arc-length form (deviation_cost.py: each of N_p + 1 equidistant points against the nearest
route segment) leaves speed out of the costs, so a filter on progress has to choose the speed. Matched in
time, against the route planner's timed reference (planning/route/reference_planner.py: the route at its
speed profile from the ego's place on it), a candidate that lags the reference — slower, or standing —
pays for the distance it falls behind, and the weights trade that against J_h and J_r: a larger w_h buys a
slower climb (docs/primitive_planner.md). The N_p + 1 times t_n are equally spaced over the horizon (the
candidates' points nearest to them); at constant speed they are the arc-length form's points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.costs.cost_config import CostInputError, DeviationCostConfig
from planning.costs.deviation_cost import gaussian_weights, wrap_abs


def time_indices(points: int, n_intervals: int) -> np.ndarray:
    """The N_p + 1 point indices nearest to equally spaced times over ``points`` samples, (N_p + 1,)."""
    return np.rint(np.linspace(0.0, points - 1, n_intervals + 1)).astype(np.intp)


@dataclass(frozen=True)
class TimedReference:
    """The reference trajectory at the candidates' time steps t = 0, dt, … (H points), in the map frame."""

    x_m: np.ndarray  # (H,)
    y_m: np.ndarray  # (H,)
    yaw_rad: np.ndarray  # (H,)

    @classmethod
    def at_times(cls, t_s: np.ndarray, x_m: np.ndarray, y_m: np.ndarray, yaw_rad: np.ndarray,
                 points: int, dt_s: float) -> "TimedReference":
        """The reference (timed points ``t_s``) resampled at 0, dt_s, … (``points`` of them); beyond its last
        time it holds its last point."""
        t = np.arange(points) * dt_s
        arrays = [np.asarray(a, dtype=np.float64) for a in (t_s, x_m, y_m, yaw_rad)]
        if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 1 or len(arrays[0]) < 1:
            raise CostInputError(f"the timed reference needs four 1-D arrays of one length, got "
                                 f"{[a.shape for a in arrays]}")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise CostInputError("the timed reference holds non-finite values")
        ts = arrays[0]
        return cls(*(np.interp(t, ts, a) for a in (arrays[1], arrays[2], np.unwrap(arrays[3]))))


def deviation_in_time(x_m: np.ndarray, y_m: np.ndarray, theta_rad: np.ndarray, reference: TimedReference,
                      config: DeviationCostConfig = DeviationCostConfig()) -> np.ndarray:
    """J_Γ of each candidate against ``reference`` at the same time steps, (m,). Candidate arrays (m, H) in the
    map frame at the reference's time steps (H = len(reference.x_m))."""
    h = len(reference.x_m)
    x_m = np.asarray(x_m, dtype=np.float64)
    if x_m.ndim != 2 or x_m.shape[1] != h:
        raise CostInputError(f"candidates of shape {x_m.shape} against a timed reference of {h} points")
    idx = time_indices(h, config.points)
    return deviation_in_time_at(x_m[:, idx], np.asarray(y_m)[:, idx], np.asarray(theta_rad)[:, idx],
                                reference, idx, config)


def deviation_in_time_at(ex: np.ndarray, ey: np.ndarray, eth: np.ndarray, reference: TimedReference,
                         idx: np.ndarray, config: DeviationCostConfig = DeviationCostConfig()) -> np.ndarray:
    """J_Γ (eqs. 12–13 in time) from the candidates' points at the time indices ``idx`` (each (m, N_p + 1))."""
    n_p = len(idx) - 1
    distance = np.hypot(ex - reference.x_m[idx], ey - reference.y_m[idx])
    heading = wrap_abs(eth - reference.yaw_rad[idx])
    j = config.distance_weight * distance + config.heading_weight * heading
    return j @ gaussian_weights(n_p) / (n_p + 1)
