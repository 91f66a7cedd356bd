"""The network's prediction as the weight learner needs it: timed points in the world frame.

The CNN-LSTM predicts H points (0.1 s … H·0.1 s) in the ego frame of the newest map stack (x forward,
the paper's "start point as origin, heading as axis"); the planner's candidates start later (the plan is
made up to a LiDAR period after the stack) at their own start pose. So the prediction is kept in the
world frame with its time axis, and read at the candidates' times (``at``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.route.resample import arc_lengths

GOAL_REACH_M = 10.0  # a finish-line crossing farther than this from the goal is another part of the route


@dataclass(frozen=True)
class PredictedTrajectory:
    stamp_ns: int  # the map stack's time: t = 0, the ego at the origin of the prediction
    t_s: np.ndarray  # (H + 1,) 0, dt, …, H·dt
    xy_m: np.ndarray  # (H + 1, 2) world frame, the ego's position first

    @classmethod
    def from_ego_frame(cls, stamp_ns: int, points_xy: np.ndarray, ego_pose: tuple[float, float, float],
                       dt_s: float = 0.1) -> "PredictedTrajectory":
        """``points_xy`` (H, 2) in the ego frame at ``ego_pose`` = (x, y, yaw) world; ValueError if not finite."""
        p = np.asarray(points_xy, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
            raise ValueError(f"a prediction must be finite (H, 2) points, got shape {p.shape}")
        x, y, yaw = (float(v) for v in ego_pose)
        c, s = np.cos(yaw), np.sin(yaw)
        world = np.column_stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]])
        return cls(int(stamp_ns), np.arange(len(p) + 1) * dt_s, np.vstack([[x, y], world]))

    def standing_at_goal(self, goal_xy_m: np.ndarray, finish_direction: np.ndarray,
                         reach_m: float = GOAL_REACH_M) -> "PredictedTrajectory":
        """The prediction with the person stopping at the route's goal: from the first point past the finish
        line (the line through ``goal_xy_m`` across ``finish_direction``, within ``reach_m`` of the goal), every
        point is where the path crosses it. The network never saw a drive end — a recording stops where the
        person stands at the goal, so no sample's 6 s future holds that stop — and near the goal it predicts
        driving on beyond it, where no candidate may go (the finish-line stage): compared with that, the
        candidates' distances say nothing of the weights. Unchanged where no
        point crosses the line, or where the ego itself is past it."""
        g = np.asarray(goal_xy_m, dtype=np.float64)
        u = np.asarray(finish_direction, dtype=np.float64)
        u = u / np.hypot(*u)
        along = (self.xy_m - g) @ u  # > 0: past the finish line
        past = np.flatnonzero(along > 0.0)
        if len(past) == 0 or past[0] == 0:
            return self
        k = int(past[0])
        t = along[k - 1] / (along[k - 1] - along[k])  # the crossing between points k − 1 and k
        crossing = self.xy_m[k - 1] + t * (self.xy_m[k] - self.xy_m[k - 1])
        if np.hypot(*(crossing - g)) > reach_m:
            return self
        xy = self.xy_m.copy()
        xy[k:] = crossing
        return PredictedTrajectory(self.stamp_ns, self.t_s, xy)

    def at(self, stamp_ns: int, t_s: np.ndarray, pose: tuple[float, float, float]) -> np.ndarray:
        """The prediction at times ``stamp_ns`` + ``t_s`` in the frame of ``pose`` (x, y, yaw world), (n, 2).

        Linear between its points; past its last point it stays there (the horizon ends — a plan made
        0.1 s after the stack reads its last 0.1 s at the 6 s point, at most one point of 60)."""
        tau = (stamp_ns - self.stamp_ns) / 1e9 + np.asarray(t_s, dtype=np.float64)
        wx = np.interp(tau, self.t_s, self.xy_m[:, 0])
        wy = np.interp(tau, self.t_s, self.xy_m[:, 1])
        x, y, yaw = (float(v) for v in pose)
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy = wx - x, wy - y
        return np.column_stack([c * dx + s * dy, -s * dx + c * dy])

    def path_from(self, stamp_ns: int, pose: tuple[float, float, float], step_s: float = 0.05
                  ) -> tuple[np.ndarray, np.ndarray]:
        """The rest of the prediction from ``stamp_ns`` on, as a path in the frame of ``pose``: (arc length
        from its first point (n,), points (n, 2)), sampled every ``step_s`` of its time."""
        t0 = (stamp_ns - self.stamp_ns) / 1e9
        t = np.append(np.arange(t0, self.t_s[-1], step_s), self.t_s[-1]) if t0 < self.t_s[-1] else self.t_s[-1:]
        xy = self.at(self.stamp_ns, t, pose)
        s = arc_lengths(xy)
        return s, xy
