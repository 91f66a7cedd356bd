"""Trajectory tracking: the timed trajectory and the ego pose in, a body twist and track speeds out.

``TrajectoryTracker(config, track_gauge_m, limits).step(TrackerInputs, now_ns) -> TrackerOutput``
(docs/design.md §3). The reference is the trajectory *at the current time* (t = now − stamp, linear
interpolation in time; yaw unwrapped first): its position, heading, speed v_r and yaw rate
ω_r = dψ_r/dt (the feed-forward: ω_r = v_r κ on a path, and also right for a turn on the spot).
Feedback is Kanayama's law, documented with its gains in vehicle/control/tracker_config.py.

The ECU closes the track-speed loops, so the measured speed is not fed back here (it would close a
second, competing speed loop); it is checked for finiteness like every input. Outputs are saturated
with one common factor (vehicle/control/track_kinematics.py: the curvature is kept).

A trajectory that is malformed (``TimedTrajectory.problem``), stale, stamped in the future, not yet
started or exhausted, a non-finite pose, or a pose farther than ``max_position_error_m`` from the
reference (tracking has failed: re-plan, do not chase), gives ``ok=False``, a reason and the zero command —
the safety gate then stops the vehicle. The tracker keeps no state: a replayed log gives the same
outputs.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from foundation.vehicle_config import VehicleLimits
from planning.timed_trajectory import NS_PER_S, TimedTrajectory
from vehicle.control.track_kinematics import saturate_tracks, tracks_from_twist, twist_from_tracks
from vehicle.control.tracker_config import TrackerConfig


@dataclass(frozen=True)
class TrackerInputs:
    """The latest trajectory (None: none received yet) and the estimated pose in the world frame."""

    trajectory: TimedTrajectory | None
    x_m: float
    y_m: float
    yaw_rad: float
    speed_mps: float


@dataclass(frozen=True)
class TrackerOutput:
    """The command and the tracking errors.

    ``cross_track_m``: reference point to the left of the vehicle (+) — the vehicle-frame y of the
    reference; ``heading_error_rad``: ψ_r − ψ wrapped to (−π, π]; ``along_track_s``: the vehicle's
    place on the trajectory in time minus the current trajectory time (negative: behind schedule),
    from the projection on the nearest segment. With ``ok`` False every number is 0 and ``reason``
    says why.
    """

    v_mps: float
    omega_radps: float
    left_mps: float
    right_mps: float
    cross_track_m: float
    heading_error_rad: float
    along_track_s: float
    ok: bool
    reason: str | None = None


@dataclass(frozen=True)
class Reference:
    """The trajectory sampled at one time."""

    x_m: float
    y_m: float
    yaw_rad: float
    speed_mps: float
    yaw_rate_radps: float


def wrap_angle(a: float) -> float:
    """To (−π, π]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


class PlanGeometry:
    """What the tracker reads of one plan every cycle, prepared once per plan (a plan is tracked for ~10
    cycles): the samples as Python lists for the interpolation, the unwrapped yaw, and the polyline's
    segments for the nearest-point search. Needs a valid trajectory (``TimedTrajectory.problem`` None)."""

    def __init__(self, trajectory: TimedTrajectory):
        yaw = np.unwrap(trajectory.yaw_rad)
        self.t = trajectory.t_s.tolist()
        self.x, self.y, self.yaw = trajectory.x_m.tolist(), trajectory.y_m.tolist(), yaw.tolist()
        self.speed = trajectory.speed_mps.tolist()
        px, py = trajectory.x_m, trajectory.y_m
        self._x0, self._y0 = px[:-1], py[:-1]
        self._sx, self._sy = np.diff(px), np.diff(py)
        length2 = self._sx * self._sx + self._sy * self._sy
        # 1 / |segment|² where the segment has a length; 0 for a standing segment (its start is the point)
        self._inv_length2 = np.divide(1.0, length2, out=np.zeros_like(length2), where=length2 > 0.0)
        self._t = trajectory.t_s

    def sample(self, t_s: float) -> Reference:
        """Linear interpolation at ``t_s`` (relative to the stamp, within ``[t_s[0], t_s[-1]]``); the yaw
        rate is the slope of the unwrapped yaw on the segment holding ``t_s``."""
        t = self.t
        k = min(max(bisect_right(t, t_s) - 1, 0), len(t) - 2)
        dt = t[k + 1] - t[k]
        w = (t_s - t[k]) / dt
        x, y, yaw, v = self.x, self.y, self.yaw, self.speed
        return Reference(x[k] + w * (x[k + 1] - x[k]), y[k] + w * (y[k + 1] - y[k]), yaw[k] + w * (yaw[k + 1] - yaw[k]),
                         v[k] + w * (v[k + 1] - v[k]), (yaw[k + 1] - yaw[k]) / dt)

    def time_of_nearest_point(self, x_m: float, y_m: float) -> float:
        """Trajectory time (relative to the stamp) of the point nearest to (x, y) on the polyline. The same
        arithmetic as clip((dx·sx + dy·sy) / |s|², 0, 1) and |u·s − d|², in place on ~60-point arrays (every
        10 ms: no temporaries, no np.clip wrapper)."""
        sx, sy = self._sx, self._sy
        dx, dy = x_m - self._x0, y_m - self._y0
        u = dx * sx
        u += dy * sy
        u *= self._inv_length2
        np.maximum(u, 0.0, out=u)
        np.minimum(u, 1.0, out=u)
        ex, ey = u * sx, u * sy
        ex -= dx
        ey -= dy
        ex *= ex
        ey *= ey
        ex += ey
        k = int(ex.argmin())
        return float(self._t[k] + u[k] * (self._t[k + 1] - self._t[k]))


def sample(trajectory: TimedTrajectory, t_s: float) -> Reference:
    """``PlanGeometry(trajectory).sample(t_s)`` (one-off use; the tracker keeps the geometry per plan)."""
    return PlanGeometry(trajectory).sample(t_s)


class TrajectoryTracker:
    def __init__(self, config: TrackerConfig, track_gauge_m: float, limits: VehicleLimits = VehicleLimits()):
        if not (math.isfinite(track_gauge_m) and track_gauge_m > 0.0):
            raise ValueError(f"track_gauge_m must be positive and finite, got {track_gauge_m}")
        self.config = config
        self.track_gauge_m = track_gauge_m
        self.limits = limits
        # A plan is immutable and is tracked for ~10 cycles: check it and prepare its geometry once.
        self._checked: tuple[TimedTrajectory, str | None, PlanGeometry | None] | None = None
        self._prepared: tuple[TimedTrajectory, str | None, PlanGeometry | None] | None = None

    def prepare(self, trajectory: TimedTrajectory) -> None:
        """Check ``trajectory`` and build its geometry now, on the caller's thread (the planner's, as each plan
        is made: ``PlannerSlot(prepare=)``), so the 100 Hz step that first tracks it finds them ready. The
        newest prepared plan is kept (one rebinding of a tuple: safe to read from the loop's thread)."""
        problem = trajectory.problem(self.limits)
        self._prepared = (trajectory, problem, PlanGeometry(trajectory) if problem is None else None)

    def _check(self, trajectory: TimedTrajectory) -> tuple[str | None, PlanGeometry | None]:
        if self._checked is None or self._checked[0] is not trajectory:
            prepared = self._prepared
            if prepared is not None and prepared[0] is trajectory:
                self._checked = prepared
            else:
                problem = trajectory.problem(self.limits)
                self._checked = (trajectory, problem, PlanGeometry(trajectory) if problem is None else None)
        return self._checked[1], self._checked[2]

    def _refuse(self, reason: str) -> TrackerOutput:
        return TrackerOutput(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, reason)

    def step(self, inputs: TrackerInputs, now_ns: int) -> TrackerOutput:
        """One control cycle. Never raises for bad contents: refuses with ``ok=False`` instead."""
        cfg, trajectory = self.config, inputs.trajectory
        if trajectory is None:
            return self._refuse("no trajectory")
        if not isinstance(trajectory, TimedTrajectory):
            return self._refuse(f"trajectory is a {type(trajectory).__name__}, not a TimedTrajectory")
        try:
            x, y, yaw, speed = (float(inputs.x_m), float(inputs.y_m), float(inputs.yaw_rad), float(inputs.speed_mps))
        except (TypeError, ValueError):
            x = y = yaw = speed = math.nan
        if not all(math.isfinite(p) for p in (x, y, yaw, speed)):
            return self._refuse(f"pose not finite: x={inputs.x_m!r} y={inputs.y_m!r} yaw={inputs.yaw_rad!r} "
                                f"speed={inputs.speed_mps!r}")
        problem, geometry = self._check(trajectory)
        if problem is not None:
            return self._refuse(f"malformed trajectory: {problem}")
        age_s = (now_ns - trajectory.stamp_ns) / NS_PER_S
        if age_s > cfg.max_plan_age_s:
            return self._refuse(f"stale trajectory: stamped {age_s:.3f} s ago (limit {cfg.max_plan_age_s} s)")
        if age_s < -cfg.max_future_stamp_s:
            return self._refuse(f"trajectory stamped {-age_s:.3f} s in the future")
        t_s = max(age_s, 0.0)
        if t_s < trajectory.t_s[0]:
            return self._refuse(f"trajectory starts at t = {trajectory.t_s[0]:.3f} s, now t = {t_s:.3f} s")
        if t_s > trajectory.t_s[-1]:
            return self._refuse(f"trajectory exhausted: ends at t = {trajectory.t_s[-1]:.3f} s, now t = {t_s:.3f} s")
        ref = geometry.sample(t_s)
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = ref.x_m - x, ref.y_m - y
        e_x, e_y = c * dx + s * dy, -s * dx + c * dy
        e_psi = wrap_angle(ref.yaw_rad - yaw)
        error_m = math.hypot(dx, dy)
        if not error_m <= cfg.max_position_error_m:
            return self._refuse(f"off the trajectory: {error_m:.3g} m from the reference (limit {cfg.max_position_error_m} m)")
        v = ref.speed_mps * math.cos(e_psi) + cfg.k_along_per_s * e_x
        omega = ref.yaw_rate_radps + ref.speed_mps * (cfg.k_cross_per_m2 * e_y + cfg.k_heading_per_m * math.sin(e_psi))
        v = max(-self.limits.max_speed_mps, min(self.limits.max_speed_mps, v))
        left, right = tracks_from_twist(v, omega, self.track_gauge_m)
        tracks = saturate_tracks(left, right, self.limits.max_track_speed_mps, self.limits.max_track_speed_difference_mps)
        v, omega = twist_from_tracks(tracks.left_mps, tracks.right_mps, self.track_gauge_m)
        along = geometry.time_of_nearest_point(x, y) - t_s
        return TrackerOutput(v, omega, tracks.left_mps, tracks.right_mps, e_y, e_psi, along, True)
