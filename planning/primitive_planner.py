"""The primitive planner (paper §4.3.3): the lowest-cost behaviour trajectory under the current weights.

Each 10 Hz plan: the behaviour clusters Γ(S_i) of the ego's state bin (§4.3.2, `planning/clusters`),
narrowed by the selection stages (planning/candidate_stages.py: drivable, stop, keep moving, goal,
progress, corridor), the four costs of the survivors on the current map stack (§4.1, `planning/costs`),
f = w·J with w/Σw (eq. 15), and the argmin — a chain of dynamically feasible primitives (§4.3.1,
`planning/primitives`), already expanded into timed points over the 6 s horizon — moved from the map frame
into the world frame as a TimedTrajectory from the plan's start (the previous plan now, stitched, or the
measured state). The weights are the configured ones or, in the human-like planner, the learner's latest.

Decisions the paper leaves open (docs/primitive_planner.md gives each one's reason): before the first
map stack the costs read flat, smooth layers; progress and the stop at the goal come from the route
planner's reference (its distance over the horizon, and whether it ends standing), since none of the four
costs rewards progress; a corridor, a finish line and a roll limit bound the candidates; the stop is a
chain of the library's own decelerate and stop primitives; standing with the nose far off the route, the
plan is a turn on the spot (planning/pivot_turn.py).

Speed: a bin's candidates are the same arrays in the map frame at every step, so their geometry-only
cost terms are prepared once (planning/candidate_cache.py), and the route's nearest-segment lookup is
kept in the world frame (planning/costs/route_window.py); a step samples two layers and queries the
route (bench/bench_planner.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from planning.candidate_cache import PreparedClusterCache
from planning.candidate_stages import STANDING_MPS, StageContext, least_cost, run_stages
from planning.hard_filters import run_hard_filters
from planning.clusters import BehaviourClusters, ClusterConfig
from planning.costs import CostConfig, CostInputError, CostLayers, checked_layers, evaluate_costs
from planning.costs.deviation_in_time import TimedReference
from planning.costs.layer_warp import layers_in_current_frame, relative_pose
from planning.costs.prepared_candidates import half_gauge_cross_slope, track_samplers
from planning.costs.route_window import RouteWindowLookup
from planning.ground_plane import cross_slope_turning
from planning.paper_weights import PAPER_WEIGHTS
from planning.pivot_turn import PivotLimits, PivotPlan, pivot_trajectory
from planning.plan_record import PlanRecord
from planning.planner import PlannerInputs
from planning.route.reference_planner import RoutePlannerConfig, RouteTrajectoryPlanner
from planning.timed_trajectory import TimedTrajectory

CONTINUE_TOLERANCE_MPS = 1.5  # the previous plan is continued while the measured speed is this close …
STITCH_POSITION_M = 1.0  # … the position this close …
STITCH_HEADING_RAD = float(np.deg2rad(15.0))  # … and the heading this close
SAME_POSE_M, SAME_POSE_RAD = 0.02, 0.002  # a map stack built closer than this to the plan's start: same frame
PIVOT_MAX_SPEED_MPS = 0.2  # a turn on the spot (planning/pivot_turn.py) only from a standstill …
PIVOT_START_RAD = float(np.deg2rad(45.0))  # … facing farther than this from the route PIVOT_LOOKAHEAD_M ahead;
PIVOT_DONE_RAD = float(np.deg2rad(5.0))  # … once turning, it turns on to within this
PIVOT_LOOKAHEAD_M = 6.0  # the point the turn faces: the route this far past the vehicle's place on it (or the goal)
PIVOT_MIN_TO_GO_M = 1.0  # at the goal (less of the route left than this) it never turns …
GOAL_REACHED_M = 1.5  # … once within this of the goal (the library's creeps from a standstill run 2.7–3.0 m: within
# about half of that none brings the vehicle closer); farther beside it (at the finish line), it turns to the goal
PIVOT_GOAL_START_RAD = float(np.deg2rad(10.0))  # … where it faces farther than this from it (the last metres'
# forward arcs, |κ| ≤ 0.1 /m, reach ~0.3 m sideways over 2.5 m: the nose must face the goal)
PIVOT_ROLL_STEP_RAD = float(np.deg2rad(10.0))  # the turn's headings checked against the roll limit
# The planner's behaviour clusters: segments from every 0.1 s of a primitive, with their start point (the
# configuration whose farthest-point orders ship with the package: planning/clusters/segment_orders.py).
PLANNER_CLUSTERS = ClusterConfig(start_step_s=0.1, include_start_point=True)
SELECTIONS = ("stages", "costs")  # how the candidates a plan chooses from are narrowed (__init__'s selection)


class PrimitivePlanner:
    def __init__(self, library, route_xy_m, weights=PAPER_WEIGHTS["base"], cost_config: CostConfig = CostConfig(),
                 cluster_config: ClusterConfig = PLANNER_CLUSTERS,
                 grid: GridConfig = GridConfig(), reference_config: RoutePlannerConfig = RoutePlannerConfig(),
                 corridor_m: float = 3.0, clusters: BehaviourClusters | None = None, max_roll_deg: float = 15.0,
                 track_gauge_m: float = 2.0, cost_every_candidate: bool = False, stitch: bool = True,
                 pivot_turns: bool = True, cache_dir=None, selection: str = "stages", obstacle_filter: bool = False):
        """``clusters``: warmed-up clusters of this library and configuration to share between planners
        (building all bins takes seconds); None builds them, their farthest-point orders from the shipped
        files or ``cache_dir`` where they are there (and into ``cache_dir`` where not: segment_orders.py). ``track_gauge_m``: where the roll limit
        samples M_h under the two tracks (the vehicle's geometry). ``cost_every_candidate``: compute the four
        costs of all m candidates, not only the filters' survivors (same choice; for analysis, ``last.costs``).
        ``stitch``: start from the previous plan where the vehicle follows it (onboard); False: every plan
        from the measured state, with κ = yaw rate / speed (replay of a run someone else drove: every
        planner then sees the same candidates in a frame). ``pivot_turns``: standing and facing far from the
        route, turn on the spot first (planning/pivot_turn.py; mode "pivot", no candidates). ``selection``:
        "stages" — the stage cascade narrows the candidates and J_Γ is measured along the route
        (planning/candidate_stages.py); "costs" — only the hard filters (planning/hard_filters.py), every
        selectable candidate costed, J_Γ against the timed reference in time (the costs choose the speed).
        ``obstacle_filter``: with "costs", keep candidates off M_o's cells too (off by default: M_o marks the
        35° wave flanks of ``undulate``, which the vehicle drives, and the filter kept it standing at the start)."""
        if selection not in SELECTIONS:
            raise ValueError(f"selection {selection!r} is not one of {', '.join(SELECTIONS)}")
        self.selection = selection
        self.obstacle_filter = obstacle_filter
        if clusters is not None and (clusters.config != cluster_config or not np.array_equal(
                clusters.library.states, library.states, equal_nan=True)):
            raise ValueError("shared clusters must be of this library and cluster configuration")
        if not cluster_config.include_start_point:
            raise ValueError("the primitive planner needs candidates with their start point (include_start_point)")
        self.library = library
        self.route_xy_m = np.asarray(route_xy_m, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.cost_config = cost_config
        if clusters is None:
            clusters = BehaviourClusters(library, cluster_config)
            clusters.warm_up(cache_dir)
        self.clusters = clusters
        geometry = GridGeometry.from_config(grid)
        self.candidates = PreparedClusterCache(self.clusters, geometry, cost_config, track_gauge_m=track_gauge_m)
        self.candidates.warm_up()  # every bin now: a plan never builds one (candidate_cache.py)
        self.route = RouteWindowLookup(self.route_xy_m, geometry, cost_config.deviation)
        self._flat = CostLayers(geometry, np.zeros(geometry.shape), np.zeros(geometry.shape))
        self._reference = RouteTrajectoryPlanner(self.route_xy_m, reference_config)
        self._dt = cluster_config.dt_s
        self.corridor_m = corridor_m
        self._max_cross_slope = float(np.tan(np.deg2rad(max_roll_deg)))
        # min–max normalisation spans the candidates of a call: then the survivors' costs depend on the rest
        self.cost_every_candidate = cost_every_candidate or cost_config.normalisation.mode == "minmax"
        self.stitch = stitch
        # drivable candidates beyond the selectable ones whose costs are computed too, for the weight
        # learner's frame (WeightConfig.candidate_set 'drivable'; set by the HumanLikePlanner); never chosen
        self.learner_sample = 0
        self.pivot_turns = pivot_turns
        self._pivot_limits = PivotLimits.for_gauge(track_gauge_m)
        self._track_gauge_m = float(track_gauge_m)
        self._geometry = geometry
        self._pivot: PivotPlan | None = None  # the turn on the spot being driven (None: none)
        self.last = PlanRecord()
        self._last_plan: TimedTrajectory | None = None
        self._last_curvature = np.zeros(0)

    def last_record(self) -> PlanRecord:
        return self.last

    def close(self) -> None:
        pass  # no thread of its own

    def _weights_tuple(self) -> tuple[float, float, float, float]:
        return tuple(float(w) for w in self.weights)

    def plan(self, inputs: PlannerInputs, now_ns: int) -> TimedTrajectory | None:
        """The least-cost candidate the stages keep (planning/candidate_stages.py) on ``inputs.maps`` (flat,
        smooth layers before the first map stack), as a trajectory in the world frame; a turn on the spot
        where the vehicle stands facing far from the route; None where no candidate is left."""
        start = self._start_state(inputs, now_ns)
        bin_, rows, cands = self.candidates.for_state(start.speed_mps, start.curvature_per_m)
        route = self.route.in_map_frame(start.x_m, start.y_m, start.yaw_rad)
        layers = self._layers_at(start, inputs)
        try:
            elevation, _ = checked_layers(layers)
        except CostInputError:
            return None  # counted by the planner slot as a failure; the plan goes stale, the gate stops
        ref = self._reference.plan(replace(inputs, x_m=start.x_m, y_m=start.y_m, yaw_rad=start.yaw_rad,
                                           speed_mps=start.speed_mps), now_ns)
        ref_distance = float(np.sum(np.hypot(np.diff(ref.x_m), np.diff(ref.y_m))))
        to_go = self._reference.length_m - self._reference.progress_m(start.x_m, start.y_m)
        pivot = self._turn_on_the_spot(start, inputs, ref_distance, to_go, now_ns, elevation)
        if pivot is not None:
            return pivot
        goal, finish = self._goal_in(start)
        # the stages' goal and corridor read each end point's offset from the route; the hard filters do not
        end_offset = (np.full(len(cands), np.nan) if self.selection == "costs"
                      else route.query(cands.at_point("x_m", -1), cands.at_point("y_m", -1))[0])
        ctx = StageContext(cands, start.speed_mps, elevation, self._max_cross_slope, ref_distance,
                           stopping=ref.speed_mps[-1] < STANDING_MPS,
                           goal_in_reach=to_go <= float(cands.length_m.max()), goal_xy_m=goal,
                           finish_direction=finish, end_offset_m=end_offset, corridor_m=self.corridor_m,
                           roll_rad=_finite_or_zero(inputs.roll_rad), pitch_rad=_finite_or_zero(inputs.pitch_rad),
                           measured_heading_rad=_finite_or_zero(inputs.yaw_rad - start.yaw_rad))
        reference = None
        if self.selection == "costs":
            obstacle = getattr(layers, "obstacle", None) if self.obstacle_filter else None
            drivable, alive = run_hard_filters(cands.valid.copy(), ctx, obstacle)
            reference = self._timed_reference(ref, start, cands.coordinates.shape[2])
        else:
            drivable, alive = run_stages(cands.valid.copy(), ctx)
        # The costs of the survivors (of all: cost_every_candidate), and of up to learner_sample more drivable
        # ones for the weight learner's frame (never chosen).
        # With selection "costs" nearly every row is selectable: all are costed (cheaper than copying the subset).
        costed = np.arange(len(cands)) if self.cost_every_candidate or self.selection == "costs" else np.union1d(
            np.flatnonzero(alive), spread_sample(np.flatnonzero(drivable & ~alive), self.learner_sample))
        try:
            # every row costed (rows are sorted and unique): the prepared set itself, no copy of its samplers
            choice = least_cost(alive, ctx, lambda rows: evaluate_costs(
                cands if len(rows) == len(cands) else cands.take(rows), layers, route, self.cost_config,
                reference).costs, self.weights, costed)
        except CostInputError:
            return None
        if choice.chosen < 0:
            return None
        k, stopping = choice.chosen, ctx.stopping
        mode = ("stop" if stopping else "primitives") + ("" if start.stitched else ", from the measured state")
        self.last = PlanRecord(len(cands), k, choice.costs, choice.total, mode, bin_, ref_distance, len(costed),
                               cands, (start.x_m, start.y_m, start.yaw_rad), now_ns, self._dt, drivable,
                               self._weights_tuple())
        c, s = np.cos(start.yaw_rad), np.sin(start.yaw_rad)
        xm, ym, theta, speed, curvature = cands.row(k)  # from the start point (t = 0) on
        x = start.x_m + c * xm - s * ym
        y = start.y_m + s * xm + c * ym
        t = np.arange(len(xm)) * self._dt
        self._last_plan = TimedTrajectory(now_ns, t, x, y, start.yaw_rad + theta, speed.copy())
        self._last_curvature = curvature.copy()
        return self._last_plan

    def _turn_on_the_spot(self, start: "StartState", inputs: PlannerInputs, ref_distance: float, to_go: float,
                          now_ns: int, elevation: np.ndarray) -> TimedTrajectory | None:
        """The pivot plan (planning/pivot_turn.py) where the vehicle stands facing more than PIVOT_START_RAD
        away from the route PIVOT_LOOKAHEAD_M ahead (the goal, nearer its end) — or is turning there and faces
        more than PIVOT_DONE_RAD away: the turn then continues from its own yaw, rate and acceleration — and
        is not at the goal (less than PIVOT_MIN_TO_GO_M of route left and within GOAL_REACHED_M of it), and
        where no heading on the way there rolls the vehicle beyond the roll limit on M_h (``elevation``, start
        frame) or on the ground plane of the measured attitude (``_turn_rolls_beyond_the_limit``). ``to_go``: the
        route left beyond the start's place on it. None: plan with primitives."""
        ref = self._reference
        # At the goal it never turns: with less than PIVOT_MIN_TO_GO_M of route left the direction to "6 m
        # ahead" is the direction to the goal, which swings round for a vehicle standing on it. But a vehicle
        # can reach the finish line beside the goal — every forward candidate then crosses the line at least
        # as far as standing does, and the goal stage's finish line keeps it standing there. Farther than
        # GOAL_REACHED_M from the goal it has not arrived: it turns to face the goal (within
        # PIVOT_GOAL_START_RAD: the last metres' forward arcs cannot correct a larger heading error), and the
        # stop's creep takes it there.
        at_line = to_go < PIVOT_MIN_TO_GO_M
        at_goal = at_line and float(np.hypot(*(ref.xy[-1] - (start.x_m, start.y_m)))) <= GOAL_REACHED_M
        if not self.pivot_turns or start.speed_mps > PIVOT_MAX_SPEED_MPS or at_goal:
            self._pivot = None
            return None
        s = min(ref.length_m - to_go + PIVOT_LOOKAHEAD_M, ref.length_m)
        tx, ty = np.interp(s, ref.s_m, ref.xy[:, 0]), np.interp(s, ref.s_m, ref.xy[:, 1])
        target = float(np.arctan2(ty - start.y_m, tx - start.x_m))
        # _pivot: the last plan was this turn. It continues from its own state while the vehicle follows it;
        # where the vehicle lags it by more than the stitching allows (start not stitched), from the measured
        # yaw and rate — still a turn, done within PIVOT_DONE_RAD: a lagging turn on loose ground, dropped at
        # once, would leave the vehicle short of facing the goal.
        turning = self._pivot is not None
        yaw, rate, accel = self._pivot.state_at(now_ns) if turning and start.stitched else (
            start.yaw_rad, float(inputs.yaw_rate_radps) if np.isfinite(inputs.yaw_rate_radps) else 0.0, 0.0)
        turn = float(np.angle(np.exp(1j * (target - yaw))))
        if abs(turn) <= (PIVOT_DONE_RAD if turning else PIVOT_GOAL_START_RAD if at_line else PIVOT_START_RAD) or \
                self._turn_rolls_beyond_the_limit(yaw - start.yaw_rad, turn, elevation, inputs, start.yaw_rad):
            self._pivot = None
            return None
        self._pivot = pivot_trajectory(start.x_m, start.y_m, yaw, target, now_ns, self._dt,
                                       ref.config.horizon_s, self._pivot_limits, rate, accel)
        plan = self._pivot.trajectory
        self.last = PlanRecord(0, -1, None, None, "pivot", (-1, -1), ref_distance, 0, None,
                               (start.x_m, start.y_m, start.yaw_rad), now_ns, self._dt, None, self._weights_tuple())
        self._last_plan = plan
        self._last_curvature = np.zeros(len(plan))  # standing: the next plan's primitives start straight
        return plan

    def _turn_rolls_beyond_the_limit(self, from_rad: float, turn_rad: float, elevation: np.ndarray,
                                     inputs: PlannerInputs, start_yaw_rad: float) -> bool:
        """Whether facing any heading of the turn (every PIVOT_ROLL_STEP_RAD from ``from_rad`` on by ``turn_rad``,
        relative to the start frame's x axis, whose yaw is ``start_yaw_rad``) at the start point rolls the
        vehicle beyond the roll limit and beyond the roll it stands at now — the primitives' roll filter, for a
        turn: on a side slope the roll changes with the heading. The roll at each heading is the steeper of a
        half gauge across M_h and the ground plane that the measured roll and pitch give
        (planning/ground_plane.py: M_h is blind under the vehicle)."""
        steps = max(int(np.ceil(abs(turn_rad) / PIVOT_ROLL_STEP_RAD)), 1)
        heading = from_rad + np.linspace(0.0, turn_rad, steps + 1)
        at_start = np.zeros_like(heading)
        on_map = half_gauge_cross_slope(elevation, track_samplers(self._geometry, at_start, at_start, heading,
                                                                   self._track_gauge_m), self._track_gauge_m)
        measured_heading = float(inputs.yaw_rad) - start_yaw_rad  # the heading the attitude was measured at
        on_plane = cross_slope_turning(_finite_or_zero(inputs.roll_rad), _finite_or_zero(inputs.pitch_rad),
                                       heading - _finite_or_zero(measured_heading))
        roll = np.maximum(on_map, on_plane)
        # beyond the limit and beyond the roll it stands at now: a turn out of a roll is allowed
        return bool(roll[1:].max() > max(self._max_cross_slope, roll[0]))

    def _start_state(self, inputs: PlannerInputs, now_ns: int) -> "StartState":
        """Where the plan starts: the previous plan at this time (stitching), or the measured state.

        Stitching, as production planners do (Apollo's trajectory stitcher): while the vehicle is within
        STITCH_POSITION_M / STITCH_HEADING_RAD / CONTINUE_TOLERANCE_MPS of the previous plan, the new plan
        starts at that plan's pose, speed and curvature now. Re-planning from the measured state instead
        removes the tracker's feedback — each plan starts exactly at the vehicle, so the tracking error
        is always zero — and a tracked vehicle that under-steers on loose ground is then never corrected.
        It would also restart every 0.1 s from a standstill primitive (never getting going) and follow every
        yaw-rate spike of a slipping track into a hard-turning bin. Farther off, the plan restarts
        at the measured pose and speed with the commanded curvature (straight for the very first plan)."""
        if not self.stitch:
            v = max(0.0, float(inputs.speed_mps))
            kappa = float(inputs.yaw_rate_radps) / v if v > 0.5 else 0.0
            return StartState(inputs.x_m, inputs.y_m, inputs.yaw_rad, v, kappa, False)
        last = self._last_plan
        t = (now_ns - last.stamp_ns) / 1e9 if last is not None else -1.0
        if last is None or not 0.0 <= t <= float(last.t_s[-1]):
            return StartState(inputs.x_m, inputs.y_m, inputs.yaw_rad, max(0.0, float(inputs.speed_mps)), 0.0, False)
        at = lambda a: float(np.interp(t, last.t_s, a))  # noqa: E731
        planned = StartState(at(last.x_m), at(last.y_m), at(last.yaw_rad), at(last.speed_mps),
                             at(self._last_curvature), True)
        dx, dy, dyaw = relative_pose((planned.x_m, planned.y_m, planned.yaw_rad), (inputs.x_m, inputs.y_m,
                                                                                  inputs.yaw_rad))
        if (np.hypot(dx, dy) > STITCH_POSITION_M or abs(dyaw) > STITCH_HEADING_RAD
                or abs(planned.speed_mps - inputs.speed_mps) > CONTINUE_TOLERANCE_MPS):
            # Restart at the measured pose and speed; the curvature stays the commanded one — the measured
            # ω / v of a tracked vehicle on rough ground swings by ±0.1 /m within a second, and a bin
            # picked from it holds only candidates turning hard that way.
            return StartState(inputs.x_m, inputs.y_m, inputs.yaw_rad, max(0.0, float(inputs.speed_mps)),
                              planned.curvature_per_m, False)
        return planned

    def _timed_reference(self, ref: TimedTrajectory, start: "StartState", points: int) -> TimedReference:
        """The route planner's reference in the start frame at the candidates' ``points`` time steps."""
        c, s = np.cos(start.yaw_rad), np.sin(start.yaw_rad)
        dx, dy = ref.x_m - start.x_m, ref.y_m - start.y_m
        return TimedReference.at_times(ref.t_s, c * dx + s * dy, -s * dx + c * dy, ref.yaw_rad - start.yaw_rad,
                                       points, self._dt)

    def finish_line(self) -> tuple[np.ndarray, np.ndarray]:
        """The route's end and its unit direction of travel there, world frame: the goal stage's finish line
        (planning/candidate_stages.py) and the one the weight learner's prediction stops at."""
        end = self._reference.xy[-1]
        direction = end - self._reference.xy[-2]
        return end, direction / np.linalg.norm(direction)

    def _goal_in(self, start: "StartState") -> tuple[np.ndarray, np.ndarray]:
        """The finish line (``finish_line``) in the start frame."""
        c, s = np.cos(start.yaw_rad), np.sin(start.yaw_rad)
        to_start = lambda v: np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1]])  # noqa: E731
        end, direction = self.finish_line()
        return to_start(end - (start.x_m, start.y_m)), to_start(direction)

    def _layers_at(self, start: "StartState", inputs: PlannerInputs):
        """The cost layers in the frame of the plan's start pose, where the candidates start. A map stack
        is built in the ego frame of the last LiDAR revolution, up to ~0.1 s ago (0.5 m at 5 m/s), and the
        start may be the stitched pose: where the two differ, M_h and M_r are resampled into the start's
        frame (planning/costs/layer_warp.py). Cost layers without the pose they were built at are taken to
        be in the measured ego's frame."""
        maps = inputs.maps
        if maps is None:
            return self._flat
        if isinstance(maps, CostLayers):
            built = maps.built_at if maps.built_at is not None else (inputs.x_m, inputs.y_m, inputs.yaw_rad)
        else:
            e = maps.ego
            built = (float(e.position_m[0]), float(e.position_m[1]), float(e.yaw_rad))
        now = (start.x_m, start.y_m, start.yaw_rad)
        dx, dy, dyaw = relative_pose(built, now)
        if np.hypot(dx, dy) < SAME_POSE_M and abs(dyaw) < SAME_POSE_RAD:
            return maps
        return layers_in_current_frame(maps, built, now, obstacle=self.obstacle_filter and self.selection == "costs")


@dataclass(frozen=True)
class StartState:
    x_m: float
    y_m: float
    yaw_rad: float
    speed_mps: float
    curvature_per_m: float
    stitched: bool  # True: the previous plan's state now; False: the measured state


def spread_sample(rows: np.ndarray, n: int) -> np.ndarray:
    """Up to ``n`` of ``rows``, evenly spread over them (the first and the last included; all if fewer)."""
    if len(rows) <= n:
        return rows
    if n <= 0:
        return rows[:0]
    return rows[np.unique(np.linspace(0, len(rows) - 1, n).round().astype(int))]


def distance_to_polyline(polyline: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance of each point (n × 2) to the polyline (k × 2)."""
    a, b = polyline[:-1][None, :, :], polyline[1:][None, :, :]
    ab = b - a
    p = points[:, None, :]
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0.0, 1.0)
    return np.min(np.linalg.norm(a + t[..., None] * ab - p, axis=2), axis=1)


def _finite_or_zero(value: float) -> float:
    """An attitude angle as a float, 0 where not finite (no attitude yet: the ground plane reads level and M_h
    alone decides the roll limit)."""
    v = float(value)
    return v if math.isfinite(v) else 0.0
