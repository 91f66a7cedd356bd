"""The primitive planner (paper §4.3.3): the lowest-cost behaviour trajectory under the current weights.

Each 10 Hz plan: the behaviour clusters Γ(S_i) of the ego's state bin (§4.3.2, `planning/clusters`),
the four costs on the current map stack (§4.1, `planning/costs`), f = w·J with w/Σw (eq. 15), and the
argmin — a chain of dynamically feasible primitives (§4.3.1, `planning/primitives`), each already
expanded primitive by primitive into timed points over the 6 s horizon — moved from the map frame into
the world frame as a TimedTrajectory starting at the ego. The weights are fixed from configuration for
now (default: the paper's base-scenario row); the weight learner plugs in through ``weights``.

Two decisions the paper leaves open, here: (1) before the first map stack exists the costs read flat,
smooth layers (only deviation and smoothness then matter); (2) within the braking distance of the
route's end the route planner lays out the stop (the primitives do not aim at a point), so the
vehicle halts on the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.cloud_transform import route_to_map
from perception.ego_state import EgoState
from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from planning.clusters import BehaviourClusters, ClusterConfig
from planning.costs import CostConfig, CostInputError, CostLayers, cost_matrix, total_cost
from planning.route_trajectory_planner import PlannerInputs, RoutePlannerConfig, RouteTrajectoryPlanner
from planning.timed_trajectory import TimedTrajectory

PAPER_WEIGHTS = {  # paper Table (cost weights per scenario): (w_h, w_r, w_Γ, w_s)
    "base": (0.184, 0.377, 0.167, 0.272), "ramp": (0.879, 0.085, 0.007, 0.028),
    "cross": (0.241, 0.542, 0.114, 0.102), "long_curve": (0.010, 0.019, 0.875, 0.097),
    "undulate": (0.848, 0.072, 0.014, 0.065), "rough": (0.177, 0.797, 0.012, 0.013),
}


START_SPEED_TOLERANCE_MPS = 0.002  # continue the very primitive state the last plan reached
PROGRESS_TOLERANCE = 0.15


@dataclass
class PlanRecord:
    """What the last plan chose, for logging and the weight learner."""

    candidates: int = 0
    chosen: int = -1
    costs: np.ndarray | None = None  # (m, 4) normalised J
    total: np.ndarray | None = None
    mode: str = ""


class PrimitivePlanner:
    wants_maps = True  # the perception planner hands over the newest map stack

    def __init__(self, library, route_xy_m, weights=PAPER_WEIGHTS["base"], cost_config: CostConfig = CostConfig(),
                 cluster_config: ClusterConfig = ClusterConfig(start_step_s=0.1, include_start_point=True), grid: GridConfig = GridConfig(),
                 stop_planner_config: RoutePlannerConfig = RoutePlannerConfig(), corridor_m: float = 3.0):
        self.library = library
        self.route_xy_m = np.asarray(route_xy_m, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.cost_config = cost_config
        self.clusters = BehaviourClusters(library, cluster_config)
        self.clusters.warm_up()
        geometry = GridGeometry.from_config(grid)
        self._flat = CostLayers(geometry, np.zeros(geometry.shape), np.zeros(geometry.shape))
        self._stop_planner = RouteTrajectoryPlanner(self.route_xy_m, stop_planner_config)
        self._brake = stop_planner_config.brake_decel_mps2
        self.last = PlanRecord()
        self._last_plan: TimedTrajectory | None = None
        self.corridor_m = corridor_m

    def plan(self, inputs: PlannerInputs, now_ns: int, stack=None) -> TimedTrajectory | None:
        remaining = self._stop_planner.length_m - self._stop_planner.progress_m(inputs.x_m, inputs.y_m)
        if remaining <= inputs.speed_mps ** 2 / (2 * self._brake) + 5.0:
            self.last = PlanRecord(mode="stop at the goal (route planner)")
            return self._stop_planner.plan(inputs, now_ns)
        # The start state continues the previous plan at this time (re-planning from the measured speed
        # would restart every 0.1 s from a standstill primitive and never get going — measured); the
        # measured state takes over when the two disagree. Curvature ω / v is straight below 1 m/s.
        v_start = self._continued_speed(inputs, now_ns)
        curvature = inputs.yaw_rate_radps / inputs.speed_mps if inputs.speed_mps > 1.0 else 0.0
        cands = self.clusters.for_state(v_start, curvature)
        ego = EgoState(np.array([inputs.x_m, inputs.y_m, 0.0]), 0.0, 0.0, inputs.yaw_rad, np.zeros(2))
        route_map = route_to_map(self.route_xy_m, ego)
        try:
            costs = cost_matrix(cands, stack if stack is not None else self._flat, route_map, self.cost_config)
        except CostInputError:
            return None  # counted by the planner slot as a failure; the plan goes stale, the gate stops
        f = total_cost(costs, self.weights)
        # Progress comes from the reference: the route's speed profile (cruise, curvature and braking caps)
        # gives the distance to cover over the horizon; the four costs choose the path among the
        # candidates that cover it best (within 15 % of the closest any candidate gets). None of J_h,
        # J_r, J_Γ, J_s rewards progress, so without this a standing candidate would always win.
        ref = self._stop_planner.plan(inputs, now_ns)
        ref_distance = float(np.sum(np.hypot(np.diff(ref.x_m), np.diff(ref.y_m))))
        covered = np.sum(np.hypot(np.diff(cands.x_m, axis=1), np.diff(cands.y_m, axis=1)), axis=1) + np.hypot(
            cands.x_m[:, 0], cands.y_m[:, 0])
        gap = np.abs(covered - ref_distance)
        f = np.where(gap <= gap.min() + PROGRESS_TOLERANCE * max(ref_distance, 1.0), f, np.inf)
        # A corridor around the route: the costs may choose a line beside it (around a rough patch), but
        # a candidate ending more than ``corridor_m`` off the route is out unless nothing else is left.
        end_off = distance_to_polyline(route_map, np.column_stack([cands.x_m[:, -1], cands.y_m[:, -1]]))
        inside = end_off <= self.corridor_m
        if np.any(inside & np.isfinite(f)):
            f = np.where(inside, f, np.inf)
        start_gap = np.abs(cands.speed_mps[:, 0] - v_start)  # candidates that start where the vehicle is
        best_start = float(start_gap[np.isfinite(f)].min()) if np.isfinite(f).any() else 0.0
        f = np.where(start_gap <= best_start + START_SPEED_TOLERANCE_MPS, f, np.inf)
        k = int(np.argmin(f))
        if not np.isfinite(f[k]):
            return None
        self.last = PlanRecord(len(f), k, costs, f, "primitives")
        c, s = np.cos(inputs.yaw_rad), np.sin(inputs.yaw_rad)
        xm, ym = cands.x_m[k], cands.y_m[k]  # from the start point (t = 0: the ego) on
        x = inputs.x_m + c * xm - s * ym
        y = inputs.y_m + s * xm + c * ym
        yaw = inputs.yaw_rad + cands.theta_rad[k]
        v = cands.speed_mps[k]
        t = cands.t_s[k] - cands.t_s[k][0]
        self._last_plan = TimedTrajectory(now_ns, t, x, y, yaw, v)
        return self._last_plan

    def _continued_speed(self, inputs: PlannerInputs, now_ns: int) -> float:
        measured = max(0.0, float(inputs.speed_mps))
        last = self._last_plan
        if last is None:
            return measured
        t = (now_ns - last.stamp_ns) / 1e9 + 0.1  # where the plan will be by the time this one is tracked
        if not 0.0 <= t <= float(last.t_s[-1]):
            return measured
        planned = float(np.interp(t, last.t_s, last.speed_mps))
        return planned if abs(planned - measured) <= 1.5 else measured


def distance_to_polyline(polyline: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance of each point (n × 2) to the polyline (k × 2)."""
    a, b = polyline[:-1][None, :, :], polyline[1:][None, :, :]
    ab = b - a
    p = points[:, None, :]
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0.0, 1.0)
    return np.min(np.linalg.norm(a + t[..., None] * ab - p, axis=2), axis=1)
