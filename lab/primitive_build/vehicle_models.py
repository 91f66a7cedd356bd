"""Vehicle models for primitive generation (paper §4.3.1: the differential constraints f_g and the bounds U),
chosen by name: ``tracked`` (skid-steer) and ``wheeled`` (kinematic bicycle) — the paper's "heterogeneous
vehicles". Each model is a set of CasADi SX functions, so that IPOPT (transcription.py) and CVODES
(verify.py) integrate the very same equations and the verifier checks the very same bounds.

Library states are always [x, y, θ, v, κ] (x forward, y left, θ counter-clockwise, REP-103); a model may
integrate its own native state and converts with ``to_library`` / ``from_library``.

Jerk: controls are piecewise constant over each 0.1 s interval, so the jerk is the jump of an acceleration
at a sample divided by the sample period — exactly what the 10 Hz trajectory hands on to the retimer.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from planning.primitives.config import VEHICLE_NAMES, PrimitiveConfig, TrackedModelConfig, WheeledModelConfig


@dataclass(frozen=True)
class VehicleModel:
    """One vehicle's equations and bounds.

    ode(x, u) -> ẋ; path(x, u) -> g with path_lb ≤ g ≤ path_ub (named by path_names), to be held at every
    instant; accelerations(x, u) -> q, whose jump at a sample over the period must stay within ±max_jerk_mps3.
    """

    name: str
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    ode: ca.Function
    path: ca.Function
    path_names: tuple[str, ...]
    path_lb: np.ndarray
    path_ub: np.ndarray
    accelerations: ca.Function
    acceleration_names: tuple[str, ...]
    max_jerk_mps3: float
    control_rate_weights: tuple[float, ...]
    to_library: ca.Function  # native state (5,) -> [x, y, θ, v, κ]
    from_library: ca.Function  # [x, y, θ, v, κ] -> native state (5,)

    @property
    def n_x(self) -> int:
        return len(self.state_names)

    @property
    def n_u(self) -> int:
        return len(self.control_names)

    def worst_path_excess(self, g: np.ndarray) -> tuple[str, float, float, float]:
        """The worst bound among rows of g (…, n_g): (name, value, bound, excess as a fraction of
        max(1, |bound|)); the excess is ≤ 0 when every row is inside its bounds."""
        g = np.atleast_2d(np.asarray(g, float))
        scale = np.maximum(1.0, np.maximum(np.abs(self.path_lb), np.abs(self.path_ub)))
        over, under = (g - self.path_ub) / scale, (self.path_lb - g) / scale
        excess = np.maximum(over, under)
        row, col = divmod(int(np.argmax(excess)), g.shape[1])
        bound = self.path_ub[col] if over[row, col] >= under[row, col] else self.path_lb[col]
        return self.path_names[col], float(g[row, col]), float(bound), float(excess[row, col])


def _unicycle(x: ca.SX, v: ca.SX, yaw_rate: ca.SX) -> list:
    return [v * ca.cos(x[2]), v * ca.sin(x[2]), yaw_rate]


def tracked_model(cfg: TrackedModelConfig) -> VehicleModel:
    """Skid-steer kinematics. State [x, y, θ, v, κ] (v: mean track speed, κ: path curvature), controls
    [a, σ] = [dv/dt, dκ/dt].

    Track speeds from ω = (v_r − v_l)/B · (1 − s) with ω = vκ:  v_{r,l} = v (1 ± B'κ),  B' = B / (2 (1 − s));
    track accelerations a_{r,l} = a ± B' (aκ + vσ). Bounds: 0 ≤ v ≤ v_max (no reversing in the library),
    |κ| ≤ κ_max, |σ| ≤ σ_max, |v_{r,l}| ≤ v_track_max, |v_r − v_l| ≤ Δv_max, |a|, |a_{r,l}| ≤ a_max,
    |v²κ| ≤ a_lat_max; jerk: the jump of a_{r,l} at each sample ≤ j_max · Δt.

    State choice: [v, κ] rather than [v_l, v_r], because κ is what the library stores and chains on and a
    curvature at v = 0 stays defined (κ = ω / v is not); the track quantities are derived and bounded.
    """
    lim = cfg.limits
    b_eff = cfg.geometry.track_gauge_m / (2.0 * (1.0 - cfg.slip_factor))
    x = ca.SX.sym("x", 5)
    u = ca.SX.sym("u", 2)
    v, k, a, sigma = x[3], x[4], u[0], u[1]
    ode = ca.Function("tracked_ode", [x, u], [ca.vertcat(*_unicycle(x, v, v * k), a, sigma)])
    v_r, v_l = v * (1 + b_eff * k), v * (1 - b_eff * k)
    a_r, a_l = a + b_eff * (a * k + v * sigma), a - b_eff * (a * k + v * sigma)
    rows = [
        ("speed_mps", v, 0.0, lim.max_speed_mps),
        ("curvature_per_m", k, -cfg.max_curvature_per_m, cfg.max_curvature_per_m),
        ("accel_mps2", a, -lim.max_accel_mps2, lim.max_accel_mps2),
        ("curvature_rate_per_ms", sigma, -cfg.max_curvature_rate_per_ms, cfg.max_curvature_rate_per_ms),
        ("track_speed_left_mps", v_l, -lim.max_track_speed_mps, lim.max_track_speed_mps),
        ("track_speed_right_mps", v_r, -lim.max_track_speed_mps, lim.max_track_speed_mps),
        ("track_speed_difference_mps", v_r - v_l, -lim.max_track_speed_difference_mps, lim.max_track_speed_difference_mps),
        ("track_accel_left_mps2", a_l, -lim.max_accel_mps2, lim.max_accel_mps2),
        ("track_accel_right_mps2", a_r, -lim.max_accel_mps2, lim.max_accel_mps2),
        ("lateral_accel_mps2", v * v * k, -cfg.max_lateral_accel_mps2, cfg.max_lateral_accel_mps2),
    ]
    identity = ca.Function("tracked_identity", [x], [x])
    return VehicleModel(
        name="tracked",
        state_names=("x_m", "y_m", "yaw_rad", "speed_mps", "curvature_per_m"),
        control_names=("accel_mps2", "curvature_rate_per_ms"),
        ode=ode,
        path=ca.Function("tracked_path", [x, u], [ca.vertcat(*[r[1] for r in rows])]),
        path_names=tuple(r[0] for r in rows),
        path_lb=np.array([r[2] for r in rows]),
        path_ub=np.array([r[3] for r in rows]),
        accelerations=ca.Function("tracked_accel", [x, u], [ca.vertcat(a_l, a_r)]),
        acceleration_names=("track_accel_left_mps2", "track_accel_right_mps2"),
        max_jerk_mps3=lim.max_jerk_mps3,
        control_rate_weights=tuple(cfg.control_rate_weights),
        to_library=identity,
        from_library=identity,
    )


def wheeled_model(cfg: WheeledModelConfig) -> VehicleModel:
    """Kinematic bicycle about the rear axle. State [x, y, θ, v, δ] (δ: front steering angle), controls
    [a, dδ/dt]; κ = tan δ / L. Bounds: 0 ≤ v ≤ v_max, |δ| ≤ δ_max, |dδ/dt| ≤ δ̇_max, |a| ≤ a_max,
    |v² tan δ / L| ≤ a_lat_max; jerk: the jump of a at each sample ≤ j_max · Δt."""
    lim = cfg.limits
    wb = cfg.wheelbase_m
    x = ca.SX.sym("x", 5)
    u = ca.SX.sym("u", 2)
    v, delta, a, delta_rate = x[3], x[4], u[0], u[1]
    k = ca.tan(delta) / wb
    ode = ca.Function("wheeled_ode", [x, u], [ca.vertcat(*_unicycle(x, v, v * k), a, delta_rate)])
    rows = [
        ("speed_mps", v, 0.0, lim.max_speed_mps),
        ("steering_angle_rad", delta, -cfg.max_steering_angle_rad, cfg.max_steering_angle_rad),
        ("accel_mps2", a, -lim.max_accel_mps2, lim.max_accel_mps2),
        ("steering_rate_radps", delta_rate, -cfg.max_steering_rate_radps, cfg.max_steering_rate_radps),
        ("lateral_accel_mps2", v * v * k, -cfg.max_lateral_accel_mps2, cfg.max_lateral_accel_mps2),
    ]
    lib = ca.SX.sym("s", 5)
    return VehicleModel(
        name="wheeled",
        state_names=("x_m", "y_m", "yaw_rad", "speed_mps", "steering_angle_rad"),
        control_names=("accel_mps2", "steering_rate_radps"),
        ode=ode,
        path=ca.Function("wheeled_path", [x, u], [ca.vertcat(*[r[1] for r in rows])]),
        path_names=tuple(r[0] for r in rows),
        path_lb=np.array([r[2] for r in rows]),
        path_ub=np.array([r[3] for r in rows]),
        accelerations=ca.Function("wheeled_accel", [x, u], [a]),
        acceleration_names=("accel_mps2",),
        max_jerk_mps3=lim.max_jerk_mps3,
        control_rate_weights=tuple(cfg.control_rate_weights),
        to_library=ca.Function("wheeled_to_library", [x], [ca.vertcat(x[0], x[1], x[2], x[3], k)]),
        from_library=ca.Function("wheeled_from_library", [lib],
                                 [ca.vertcat(lib[0], lib[1], lib[2], lib[3], ca.atan(wb * lib[4]))]),
    )


def make_model(vehicle: str, config: PrimitiveConfig) -> VehicleModel:
    """The model called ``vehicle`` ("tracked" or "wheeled"); ValueError naming it when unknown."""
    if vehicle == "tracked":
        return tracked_model(config.tracked)
    if vehicle == "wheeled":
        return wheeled_model(config.wheeled)
    raise ValueError(f"unknown vehicle {vehicle!r}: expected one of {', '.join(VEHICLE_NAMES)}")
