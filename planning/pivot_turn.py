"""A turn on the spot: the plan of a standing tracked vehicle that faces away from where it must go.

Beyond the paper. The primitive library drives forward on arcs of at most |κ| = 0.1 /m (a 10 m radius):
a vehicle standing beside the route with its nose far off the route's direction has no forward candidate
that rejoins the route soon — near the goal none at all, when the goal lies inside both turning circles,
and every candidate then either stands or drives off. A tracked vehicle turns
in place instead: the tracks run at ±ω·gauge/2, and the tracker already follows such a plan (its yaw
rate is the feed-forward, its position the hold).

``pivot_trajectory`` is that plan: the position held, the yaw taken from the current yaw (and yaw rate /
acceleration, so that a re-plan continues the turn) to the target heading along ruckig's jerk-limited,
time-optimal profile (offline calculation of one DoF, no intermediate waypoints), then held to the
end of the horizon. ``PivotLimits.for_gauge`` keeps each track within a turn rate, acceleration and jerk
a tracked vehicle manages on loose ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from planning.timed_trajectory import TimedTrajectory

PIVOT_TRACK_SPEED_MPS = 0.5  # each track's speed in the turn: slow enough not to dig the tracks into sand
PIVOT_TRACK_ACCEL_MPS2 = 0.5  # a third of the 1.5 m/s² drive limit
PIVOT_TRACK_JERK_MPS3 = 2.0  # well within the 5 m/s³ drive limit


@dataclass(frozen=True)
class PivotLimits:
    max_yaw_rate_radps: float
    max_yaw_accel_radps2: float
    max_yaw_jerk_radps3: float

    @classmethod
    def for_gauge(cls, track_gauge_m: float) -> "PivotLimits":
        """Yaw limits for tracks at ±(gauge / 2)·ω: the track limits above over half the gauge (2 m gauge:
        0.5 rad/s, 0.5 rad/s², 2 rad/s³)."""
        if not (math.isfinite(track_gauge_m) and track_gauge_m > 0):
            raise ValueError(f"track_gauge_m must be positive, got {track_gauge_m}")
        half = 0.5 * track_gauge_m
        return cls(PIVOT_TRACK_SPEED_MPS / half, PIVOT_TRACK_ACCEL_MPS2 / half, PIVOT_TRACK_JERK_MPS3 / half)


@dataclass(frozen=True)
class PivotPlan:
    trajectory: TimedTrajectory  # world frame, speed 0 throughout
    profile: Trajectory  # ruckig's yaw profile, relative to the first yaw; continue it with ``state_at``

    def state_at(self, now_ns: int) -> tuple[float, float, float]:
        """(yaw, yaw rate, yaw acceleration) of the turn at ``now_ns`` (held after its end)."""
        t = min(max((now_ns - self.trajectory.stamp_ns) / 1e9, 0.0), self.profile.duration)
        p, v, a = self.profile.at_time(t)
        return float(self.trajectory.yaw_rad[0]) + p[0], v[0], a[0]


def pivot_trajectory(x_m: float, y_m: float, yaw_rad: float, target_yaw_rad: float, now_ns: int,
                     dt_s: float, horizon_s: float, limits: PivotLimits, yaw_rate_radps: float = 0.0,
                     yaw_accel_radps2: float = 0.0) -> PivotPlan:
    """The turn on the spot at (x, y) from ``yaw_rad`` (turning at ``yaw_rate_radps``, accelerating at
    ``yaw_accel_radps2``, each clipped to the limits) to ``target_yaw_rad`` the short way round, sampled
    every ``dt_s`` over ``horizon_s``. ValueError for non-finite input or a profile ruckig refuses."""
    values = (x_m, y_m, yaw_rad, target_yaw_rad, yaw_rate_radps, yaw_accel_radps2, dt_s, horizon_s)
    if not all(math.isfinite(v) for v in values) or dt_s <= 0 or horizon_s < dt_s:
        raise ValueError(f"pivot: non-finite or non-positive input {values}")
    inp = InputParameter(1)
    inp.current_position = [0.0]
    inp.current_velocity = [float(np.clip(yaw_rate_radps, -limits.max_yaw_rate_radps, limits.max_yaw_rate_radps))]
    inp.current_acceleration = [float(np.clip(yaw_accel_radps2, -limits.max_yaw_accel_radps2,
                                              limits.max_yaw_accel_radps2))]
    inp.target_position = [math.remainder(target_yaw_rad - yaw_rad, 2.0 * math.pi)]  # the short way, [−π, π]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_velocity = [limits.max_yaw_rate_radps]
    inp.max_acceleration = [limits.max_yaw_accel_radps2]
    inp.max_jerk = [limits.max_yaw_jerk_radps3]
    profile = Trajectory(1)
    result = Ruckig(1).calculate(inp, profile)
    if result not in (Result.Working, Result.Finished):
        raise ValueError(f"pivot: ruckig refused the turn ({result})")
    t = np.arange(int(round(horizon_s / dt_s)) + 1) * dt_s
    yaw = np.array([profile.at_time(min(ti, profile.duration))[0][0] for ti in t]) + yaw_rad
    n = len(t)
    trajectory = TimedTrajectory(now_ns, t, np.full(n, float(x_m)), np.full(n, float(y_m)), yaw, np.zeros(n))
    return PivotPlan(trajectory, profile)
