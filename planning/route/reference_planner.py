"""The route planner: a timed trajectory along the global route — the primitive planner's reference
(the distance to cover over the horizon, and whether it ends standing at the goal) and, with
``[planner] kind = "route"``, a planner of its own for runs without the primitive library.

It projects the ego onto the route (monotonic progress, so a route passing near itself is never short-cut) and lays
out the next ``horizon_s`` of the route at a speed profile that respects the lateral-acceleration cap
(v ≤ sqrt(a_lat / |κ|)), the acceleration and braking limits (forward / backward passes over arc
length, v² ≤ v₀² + 2 a s) and a stop at the route's end. The trajectory starts on the route at the
ego's projection; converging onto it is the tracker's job.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from foundation.config import StrictModel
from planning.planner import PlannerInputs
from planning.route.localisation import earliest_nearest
from planning.route.resample import resample_route
from planning.timed_trajectory import TimedTrajectory


class RoutePlannerConfig(StrictModel):
    """The speed profile along the route; the runtime caps the first four by the vehicle's limits."""

    cruise_speed_mps: float = Field(5.0, gt=0.0)
    max_lateral_accel_mps2: float = Field(1.0, gt=0.0)
    accel_mps2: float = Field(0.8, gt=0.0)
    brake_decel_mps2: float = Field(0.8, gt=0.0)
    horizon_s: float = Field(6.0, gt=0.0, description="the plan's length in time (the primitives' 6 s)")
    step_s: float = Field(0.1, gt=0.0, description="the plan's point spacing in time")
    resample_m: float = Field(0.5, gt=0.0, description="the route's arc-length step")
    search_window_m: float = Field(20.0, gt=0.0, description="how far ahead of the last progress a pose is looked for")
    goal_tolerance_m: float = Field(1.0, gt=0.0)
    replan_speed_tolerance_mps: float = Field(
        1.5, gt=0.0, description="the previous plan's speed is continued while the measured one is this close")


class RouteTrajectoryPlanner:
    def __init__(self, route_xy_m: np.ndarray, config: RoutePlannerConfig = RoutePlannerConfig()):
        self.s_m, self.xy = resample_route(route_xy_m, config.resample_m)
        n = len(self.s_m)
        d = np.gradient(self.xy, self.s_m, axis=0)
        self.yaw = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        curvature = np.gradient(self.yaw, self.s_m)
        v_curve = np.sqrt(config.max_lateral_accel_mps2 / np.maximum(np.abs(curvature), 1e-6))
        self.v_cap = np.minimum(config.cruise_speed_mps, v_curve)
        # Stop at the end: backward pass of the braking limit from v = 0.
        v = self.v_cap.copy()
        v[-1] = 0.0
        ds = np.diff(self.s_m)
        for i in range(n - 2, -1, -1):
            v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2 * config.brake_decel_mps2 * ds[i]))
        self.v_cap = v
        self.config = config
        self.length_m = float(self.s_m[-1])
        self._progress_m = 0.0
        self._localised = False  # the first call searches the whole route
        self._last: TimedTrajectory | None = None

    def progress_m(self, x_m: float, y_m: float) -> float:
        """Arc length of the ego's projection, searched forward of the last progress only — the first time
        over the whole route: a vehicle engaged (or the service restarted) mid-route is found where it is, not
        search_window_m per call from the route's start (300 m in, 15 plans — 1.5 s — to get there, each
        aiming back towards the start; a standing vehicle turned on the spot to face it)."""
        c = self.config
        if not self._localised:  # the earliest place as near as the nearest (planning/route/localisation.py)
            k = earliest_nearest(np.hypot(self.xy[:, 0] - x_m, self.xy[:, 1] - y_m))  # ValueError: non-finite pose
            self._progress_m, self._localised = float(self.s_m[k]), True
            return self._progress_m
        lo = np.searchsorted(self.s_m, self._progress_m - 1.0)
        hi = np.searchsorted(self.s_m, self._progress_m + c.search_window_m) + 1
        pts = self.xy[lo:hi]
        k = int(np.argmin(np.hypot(pts[:, 0] - x_m, pts[:, 1] - y_m)))
        self._progress_m = max(self._progress_m, float(self.s_m[lo + k]))
        return self._progress_m

    def goal_reached(self, x_m: float, y_m: float) -> bool:
        return self.length_m - self.progress_m(x_m, y_m) <= self.config.goal_tolerance_m

    def last_record(self) -> None:
        return None  # the route planner chooses nothing: no /planning/plan record

    def close(self) -> None:
        pass

    def plan(self, inputs: PlannerInputs, now_ns: int) -> TimedTrajectory:
        """The route's next ``horizon_s`` from the ego's projection at the speed profile (maps unused)."""
        c = self.config
        s0 = self.progress_m(inputs.x_m, inputs.y_m)
        t = np.arange(0.0, c.horizon_s + 1e-9, c.step_s)
        s = np.empty_like(t)
        v = np.empty_like(t)
        s[0], v[0] = s0, self._start_speed(inputs.speed_mps, now_ns)
        for k in range(1, len(t)):  # integrate along the speed profile with the acceleration limit
            cap = float(np.interp(s[k - 1], self.s_m, self.v_cap))
            v[k] = min(cap, v[k - 1] + c.accel_mps2 * c.step_s) if v[k - 1] <= cap else max(
                cap, v[k - 1] - c.brake_decel_mps2 * c.step_s)
            s[k] = min(self.length_m, s[k - 1] + 0.5 * (v[k - 1] + v[k]) * c.step_s)
        v[0] = min(v[0], float(np.interp(s0, self.s_m, self.v_cap)) + c.accel_mps2 * c.step_s)
        x = np.interp(s, self.s_m, self.xy[:, 0])
        y = np.interp(s, self.s_m, self.xy[:, 1])
        yaw = np.interp(s, self.s_m, self.yaw)
        self._last = TimedTrajectory(now_ns, t, x, y, yaw, v)
        return self._last

    def _start_speed(self, measured_mps: float, now_ns: int) -> float:
        """Continue the previous plan's speed at this time (re-planning from the measured speed would never
        let a lagging vehicle accelerate); fall back to the measured speed when they disagree."""
        measured = max(0.0, float(measured_mps))
        last = self._last
        if last is None:
            return measured
        t = (now_ns - last.stamp_ns) / 1e9
        if not 0.0 <= t <= float(last.t_s[-1]):
            return measured
        planned = float(np.interp(t, last.t_s, last.speed_mps))
        return planned if abs(planned - measured) <= self.config.replan_speed_tolerance_mps else measured
