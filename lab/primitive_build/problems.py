"""The list of optimal-control problems of a library: one per (speed bin × curvature bin × behaviour), in
the library's index order p = (speed_idx · n_curvature + curvature_idx) · n_behaviour + behaviour_idx.

A problem that cannot be posed (its end bin does not exist, its start or end state breaks a bound even at
rest, a lateral shift from standstill) carries a ``reason`` and is reported by name, never dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lab.primitive_build.vehicle_models import VehicleModel
from planning.primitives.behaviours import BEHAVIOURS, end_bin
from planning.primitives.config import PrimitiveConfig


@dataclass(frozen=True)
class PrimitiveProblem:
    """One OCP. ``shift_target``: None, or (x, y, θ, n_x, n_y) for a lateral shift: (x, y) is the keep arc's
    end moved by ±lateral_shift_m along its left normal (n_x, n_y); the end point must have zero offset from
    it along that normal (the along-track position stays free) and end with heading θ.
    ``reason``: None when the problem can be posed, else why it is infeasible before solving."""

    index: int
    name: str
    speed_idx: int
    curvature_idx: int
    behaviour_idx: int
    end_speed_idx: int
    end_curvature_idx: int
    start_speed_mps: float
    start_curvature_per_m: float
    end_speed_mps: float
    end_curvature_per_m: float
    shift_target: tuple[float, float, float, float, float] | None
    reason: str | None


def problem_name(behaviour: str, speed_mps: float, curvature_per_m: float) -> str:
    """E.g. ``accelerate@v=3.00m/s,k=+0.05/m``."""
    return f"{behaviour}@v={speed_mps:.2f}m/s,k={curvature_per_m:+.2f}/m"


def keep_arc_end(speed_mps: float, curvature_per_m: float, duration_s: float) -> tuple[float, float, float]:
    """(x, y, θ) after ``duration_s`` at constant speed and curvature from the origin, heading 0."""
    s = speed_mps * duration_s
    theta = curvature_per_m * s
    if abs(curvature_per_m) < 1e-12:
        return s, 0.0, 0.0
    return math.sin(theta) / curvature_per_m, (1.0 - math.cos(theta)) / curvature_per_m, theta


def _rest_violation(model: VehicleModel, speed_mps: float, curvature_per_m: float) -> str | None:
    """Why the steady state (v, κ) with zero controls breaks a bound, or None."""
    native = np.asarray(model.from_library([0.0, 0.0, 0.0, speed_mps, curvature_per_m])).ravel()
    if not np.all(np.isfinite(native)):
        return f"curvature {curvature_per_m:+.3f} 1/m has no state for this vehicle"
    g = np.asarray(model.path(native, np.zeros(model.n_u))).ravel()
    name, value, bound, excess = model.worst_path_excess(g)
    if excess > 0:
        return f"{name} {value:.3f} beyond {bound:.3f}"
    return None


def enumerate_problems(config: PrimitiveConfig, model: VehicleModel) -> list[PrimitiveProblem]:
    """All problems of ``config`` for ``model``, in library index order."""
    speeds, curvatures = config.speed_bins_mps, config.curvature_bins_per_m
    out: list[PrimitiveProblem] = []
    for i_v, v0 in enumerate(speeds):
        for i_k, k0 in enumerate(curvatures):
            start_reason = _rest_violation(model, v0, k0)
            for i_b, behaviour in enumerate(config.behaviours):
                spec = BEHAVIOURS[behaviour]
                e_v, e_k = end_bin(spec, i_v, i_k)
                reason: str | None = None
                if start_reason is not None:
                    reason = f"start state outside bounds: {start_reason}"
                elif not 0 <= e_v < len(speeds):
                    reason = f"no speed bin {'above' if e_v >= len(speeds) else 'below'} {v0:.2f} m/s"
                elif not 0 <= e_k < len(curvatures):
                    side = "left of" if e_k >= len(curvatures) else "right of"
                    reason = f"no curvature bin {side} {k0:+.3f} 1/m"
                v1 = speeds[e_v] if 0 <= e_v < len(speeds) else math.nan
                k1 = curvatures[e_k] if 0 <= e_k < len(curvatures) else math.nan
                if reason is None:
                    end_reason = _rest_violation(model, v1, k1)
                    if end_reason is not None:
                        reason = f"end state outside bounds: {end_reason}"
                target = None
                if spec.shift_sign:
                    if reason is None and v0 <= 0.0:
                        reason = "a lateral shift needs speed: the start bin is at 0 m/s"
                    xa, ya, tha = keep_arc_end(v0, k0, config.duration_s)
                    nx, ny = -math.sin(tha), math.cos(tha)
                    d = spec.shift_sign * config.lateral_shift_m
                    target = (xa + d * nx, ya + d * ny, tha, nx, ny)
                out.append(PrimitiveProblem(
                    index=len(out), name=problem_name(behaviour, v0, k0),
                    speed_idx=i_v, curvature_idx=i_k, behaviour_idx=i_b,
                    end_speed_idx=e_v, end_curvature_idx=e_k,
                    start_speed_mps=v0, start_curvature_per_m=k0, end_speed_mps=v1, end_curvature_per_m=k1,
                    shift_target=target, reason=reason,
                ))
    return out
