"""A pure-pursuit route follower: the simulator's own driver in `offroad sim` (no controller, no CAN).

step(pose, now_ns) -> (left, right) track speeds. Curvature to the look-ahead point on the route,
κ = 2 sin α / L (pure pursuit); speed limited by the lateral-acceleration cap, v ≤ sqrt(a_lat / |κ|),
and by the distance left to the goal, v ≤ sqrt(2 a_brake d); tracks v ∓ ω B / 2 with ω = v κ.
Progress along the route is monotonic, so a route that passes near itself is never short-cut.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from foundation.config import StrictModel
from planning.route.localisation import earliest_nearest


class FollowerConfig(StrictModel):
    cruise_speed_mps: float = Field(5.0, gt=0.0)
    lookahead_min_m: float = Field(5.0, gt=0.0, description="the look-ahead distance L at a standstill")
    lookahead_time_s: float = Field(1.2, ge=0.0, description="L grows by this many seconds of travel")
    max_lateral_accel_mps2: float = Field(1.5, gt=0.0)
    brake_decel_mps2: float = Field(0.8, gt=0.0)
    goal_tolerance_m: float = Field(2.0, gt=0.0)
    search_window_m: float = Field(15.0, gt=0.0, description="how far ahead of the last progress a pose is looked for")


@dataclass(frozen=True)
class Pose2D:
    x_m: float
    y_m: float
    yaw_rad: float
    speed_mps: float = 0.0


@dataclass(frozen=True)
class TrackCommand:
    left_mps: float
    right_mps: float
    speed_mps: float
    curvature_per_m: float
    cross_track_m: float
    goal_reached: bool


class RouteFollower:
    def __init__(self, route_xy_m: np.ndarray, track_gauge_m: float, config: FollowerConfig = FollowerConfig()):
        route = np.asarray(route_xy_m, dtype=np.float64)
        if route.ndim != 2 or route.shape[1] != 2 or len(route) < 2 or not np.all(np.isfinite(route)):
            raise ValueError(f"route must be a finite (K>=2, 2) polyline, got shape {route.shape}")
        self.route = route
        seg = np.diff(route, axis=0)
        self._seg = seg
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        if np.any(self._seg_len <= 0):
            raise ValueError("route holds repeated consecutive points")
        self._s_at = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self.length_m = float(self._s_at[-1])
        self.gauge_m = track_gauge_m
        self.config = config
        self.progress_m = 0.0
        self.goal_reached = False
        self._localised = False  # the first step searches the whole route (engaged mid-route)

    def _project(self, x: float, y: float) -> tuple[float, float]:
        """Arc length and signed lateral offset (left +) of the closest route point near current progress
        (the first time: anywhere on the route)."""
        window = (self._s_at[1:] >= self.progress_m - 1.0) & (self._s_at[:-1] <= self.progress_m + self.config.search_window_m)
        first = not self._localised
        if first:
            window[:] = True
        idx = np.nonzero(window)[0]
        p = np.array([x, y])
        rel = p - self.route[idx]
        t = np.clip(np.einsum("ij,ij->i", rel, self._seg[idx]) / self._seg_len[idx] ** 2, 0.0, 1.0)
        closest = self.route[idx] + t[:, None] * self._seg[idx]
        d = np.hypot(*(p - closest).T)
        k = earliest_nearest(d) if first else int(np.argmin(d))  # planning/route/localisation.py
        self._localised = True
        seg = self._seg[idx[k]]
        cross = seg[0] * (p - closest[k])[1] - seg[1] * (p - closest[k])[0]
        return float(self._s_at[idx[k]] + t[k] * self._seg_len[idx[k]]), math.copysign(float(d[k]), cross)

    def point_at(self, s_m: float) -> np.ndarray:
        s = min(max(s_m, 0.0), self.length_m)
        k = int(np.clip(np.searchsorted(self._s_at, s, side="right") - 1, 0, len(self._seg) - 1))
        return self.route[k] + (s - self._s_at[k]) / self._seg_len[k] * self._seg[k]

    def step(self, pose: Pose2D, now_ns: int) -> TrackCommand:
        cfg = self.config
        s, lateral = self._project(pose.x_m, pose.y_m)
        self.progress_m = max(self.progress_m, s)
        remaining = self.length_m - self.progress_m
        if self.goal_reached or remaining <= cfg.goal_tolerance_m:
            self.goal_reached = True
            return TrackCommand(0.0, 0.0, 0.0, 0.0, lateral, True)
        lookahead = max(cfg.lookahead_min_m, cfg.lookahead_time_s * abs(pose.speed_mps))
        target = self.point_at(self.progress_m + lookahead)
        dx, dy = target[0] - pose.x_m, target[1] - pose.y_m
        alpha = math.atan2(dy, dx) - pose.yaw_rad
        distance = max(math.hypot(dx, dy), 1e-3)
        curvature = 2.0 * math.sin(alpha) / distance
        speed = min(cfg.cruise_speed_mps,
                    math.sqrt(cfg.max_lateral_accel_mps2 / max(abs(curvature), 1e-6)),
                    math.sqrt(2.0 * cfg.brake_decel_mps2 * max(remaining - cfg.goal_tolerance_m, 0.0)) + 0.3)
        if math.cos(alpha) < 0.0:  # target behind: turn on the spot towards it
            speed = 0.0
            omega = math.copysign(0.6, math.sin(alpha))
        else:
            omega = speed * curvature
        half = self.gauge_m / 2.0
        return TrackCommand(speed - omega * half, speed + omega * half, speed, curvature, lateral, False)
