"""The primitive planner (paper §4.3.3): the lowest-cost behaviour trajectory under the current weights.

Each 10 Hz plan: the behaviour clusters Γ(S_i) of the ego's state bin (§4.3.2, `planning/clusters`),
the four costs on the current map stack (§4.1, `planning/costs`), f = w·J with w/Σw (eq. 15), and the
argmin — a chain of dynamically feasible primitives (§4.3.1, `planning/primitives`), each already
expanded primitive by primitive into timed points over the 6 s horizon — moved from the map frame into
the world frame as a TimedTrajectory from the plan's start (the previous plan now, stitched, or the
measured state). The weights are fixed from configuration for
now (default: the paper's base-scenario row); the weight learner plugs in through ``weights``.

Decisions the paper leaves open, here: (1) before the first map stack exists the costs read flat,
smooth layers (only deviation and smoothness then matter); (2) progress and the stop at the goal come
from the reference — the route's speed profile (cruise, curvature and braking caps, a stop at the
route's end, planning/route_trajectory_planner.py) gives the distance to cover over the horizon and
whether the horizon ends standing; the candidates that match it best are the ones the costs choose
among (none of J_h, J_r, J_Γ, J_s rewards progress, so otherwise standing still would always win);
(3) a corridor around the route bounds the candidates' end points, a finish line through the goal
bounds how far they run, and a roll limit keeps them off side slopes (beyond the paper: J_h sees only
the slope along a path). The stop itself is a chain of the library's decelerate and stop primitives,
like every other manoeuvre: it starts wherever the vehicle is, not on the route; (4) standing with the
nose far off the route, the plan is a turn on the spot instead (planning/pivot_turn.py, beyond the paper).
docs/primitive_planner.md explains each choice and what was measured without it.

Speed: a bin's candidates are the same arrays in the map frame at every step, so their geometry-only
cost terms are prepared once (planning/candidate_cache.py), and the route's nearest-segment lookup is
kept in the world frame (planning/costs/route_window.py); a step samples two layers and queries the
route (bench/bench_planner.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from planning.candidate_cache import PreparedClusterCache
from planning.clusters import BehaviourClusters, ClusterConfig
from planning.costs import CostConfig, CostInputError, CostLayers, checked_layers, evaluate_costs, total_cost
from planning.costs.layer_warp import layers_in_current_frame, relative_pose
from planning.costs.prepared_candidates import half_gauge_cross_slope, track_samplers
from planning.costs.route_window import RouteWindowLookup
from planning.paper_weights import PAPER_WEIGHTS
from planning.pivot_turn import PivotLimits, PivotPlan, pivot_trajectory
from planning.route_trajectory_planner import PlannerInputs, RoutePlannerConfig, RouteTrajectoryPlanner
from planning.timed_trajectory import TimedTrajectory

START_SPEED_TOLERANCE_MPS = 0.5  # candidates start within half a speed bin of the start speed (the clusters' filter)
PROGRESS_TOLERANCE = 0.15  # candidates within 15 % of the reference distance (of the closest any gets)
MOVING_SHARE = 0.5  # within reach of the goal, before the corridor: at least half the reference distance
CONTINUITY_COST_PER_MPS = 0.5  # normalised cost units (the four J are O(1)) per m/s of speed step at the start
STANDING_MPS = 0.05  # a candidate ending slower than this ends standing
STOP_SPEED_MARGIN_MPS = 0.1  # a stopping plan never runs faster than the start speed + this …
STOP_CREEP_MPS = 1.0  # … or than this + the margin where the start is slower (standing short of the goal)
GOAL_TOLERANCE_M = 0.5  # finish line overrun allowed; stopping: within this of the closest stop to the goal
CORRIDOR_SLACK_M = 1.0  # outside the corridor: candidates ending within this of the closest to the route
GOAL_CORRIDOR_M = 1.0  # the corridor once the goal is within reach: a stop cannot move sideways onto the goal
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


@dataclass
class PlanRecord:
    """What the last plan chose, for logging and the weight learner."""

    candidates: int = 0
    chosen: int = -1
    costs: np.ndarray | None = None  # (m, 4) normalised J; NaN rows: filtered out before costing
    total: np.ndarray | None = None  # (m,) f = w·J (+ the continuity cost), +inf where filtered out
    mode: str = ""
    bin: tuple[int, int] = (-1, -1)
    reference_distance_m: float = 0.0
    costed: int = 0  # candidates whose four costs were computed (the filters' survivors, or all)
    prepared: object = None  # the PreparedCandidates the rows index (map frame of the start pose; shared arrays)
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # world x, y, yaw of the candidates' start
    stamp_ns: int = 0  # the plan's time: every candidate's t = 0
    dt_s: float = 0.1  # the candidates' point spacing in time
    drivable: np.ndarray | None = None  # (m,) bool: drivable from the start state (start speed, roll limit); the
    # selectable ones are among them, and the weight learner may weigh the costed rest (learner_sample)


class PrimitivePlanner:
    wants_maps = True  # the perception planner hands over the newest map stack

    def __init__(self, library, route_xy_m, weights=PAPER_WEIGHTS["base"], cost_config: CostConfig = CostConfig(),
                 cluster_config: ClusterConfig = ClusterConfig(start_step_s=0.1, include_start_point=True),
                 grid: GridConfig = GridConfig(), reference_config: RoutePlannerConfig = RoutePlannerConfig(),
                 corridor_m: float = 3.0, clusters: BehaviourClusters | None = None, max_roll_deg: float = 15.0,
                 track_gauge_m: float = 2.0, cost_every_candidate: bool = False, stitch: bool = True,
                 pivot_turns: bool = True):
        """``clusters``: warmed-up clusters of this library and configuration to share between planners
        (building all bins takes seconds); None builds them. ``track_gauge_m``: where the roll limit
        samples M_h under the two tracks (the vehicle's geometry). ``cost_every_candidate``: compute the four
        costs of all m candidates, not only the filters' survivors (same choice; for analysis, ``last.costs``).
        ``stitch``: start from the previous plan where the vehicle follows it (onboard); False: every plan
        from the measured state, with κ = yaw rate / speed (replay of a run someone else drove: every
        planner then sees the same candidates in a frame). ``pivot_turns``: standing and facing far from the
        route, turn on the spot first (planning/pivot_turn.py; mode "pivot", no candidates)."""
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
            clusters.warm_up()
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

    def plan(self, inputs: PlannerInputs, now_ns: int, stack=None) -> TimedTrajectory | None:
        start = self._start_state(inputs, now_ns)
        bin_, rows, cands = self.candidates.for_state(start.speed_mps, start.curvature_per_m)
        route = self.route.in_map_frame(start.x_m, start.y_m, start.yaw_rad)
        layers = self._layers_at(start, inputs, stack)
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
        stopping = ref.speed_mps[-1] < STANDING_MPS
        # Filters, hardest first; each keeps the candidates it prefers unless none of those is left. None of
        # them reads a cost, and the costs of a candidate do not depend on the others (fixed-scale
        # normalisation), so the four costs are computed for the survivors only (about a tenth of m).
        alive = cands.valid.copy()
        # 1. Drivable now: the candidate starts near the start state's speed (the clusters match κ too);
        # the step is absorbed by the tracker and ruckig. Requiring the exact speed instead leaves only the
        # segments of the very primitive being driven — committed for up to 3 s, the vehicle could neither
        # return to the route nor stop in time (measured: parallel 2.5 m off for 40 m, overruns of 9 m).
        start_gap = np.abs(cands.at_point("speed_mps", 0) - start.speed_mps)
        alive = _prefer(alive, start_gap <= np.min(start_gap[alive], initial=np.inf) + START_SPEED_TOLERANCE_MPS)
        # … and safe: no candidate that would drive at more than max_roll_deg of roll (cross slope of M_h
        # under the two tracks). Beyond the paper: J_h only sees the slope along the path, and on
        # long_curve the plan ran along the road bed's embankment at 33° of roll (measured).
        alive = _prefer(alive, cands.max_cross_slope(elevation) <= self._max_cross_slope)
        drivable = alive.copy()
        goal, finish = self._goal_in(start)
        goal_in_reach = to_go <= float(cands.length_m.max())
        end_off, _ = route.query(cands.at_point("x_m", -1), cands.at_point("y_m", -1))
        if stopping:
            # 2. The reference stands at the goal within the horizon: so must the plan — and never faster than
            # now on the way: otherwise the costs (none of which sees speed) picked stops that first sped up and
            # then braked at the library's limit, which the tracker's along-track feedback pushes past what
            # the tracks can do (measured on the 320 m `base`: 3.4 -> 4.1 m/s inside the stop, 2.2 m past the goal).
            # From a crawl or a standstill short of the goal it may creep up to STOP_CREEP_MPS: without that
            # a vehicle that stood 2.2 m short of the goal could only choose to stand (measured on `cross`
            # with adaptive weights: 88 s standing there until the time limit).
            # Before the corridors and the finish line (2a, 2b), which only choose among such stops: after them,
            # a vehicle standing more than a creep's reach (2.7–3.0 m, straight: at 0 m/s a turn only changes
            # the curvature state) beside the route kept, by the corridor, only candidates that stand first
            # and then run onto the route — neither standing at their end nor within the creep's speed. Each
            # was re-planned from its standing start the next cycle, so the vehicle never moved (measured on
            # `undulate`, a smoothed learner: 6.8 m beside the goal, 100 s, to the time limit). Now it creeps
            # straight as near the goal as it can, and standing there turns on the spot to face the goal.
            alive = _prefer(alive, cands.at_point("speed_mps", -1) < STANDING_MPS)
            alive = _prefer(alive, cands.speed_mps.max(axis=1)
                            <= max(start.speed_mps, STOP_CREEP_MPS) + STOP_SPEED_MARGIN_MPS)
        elif goal_in_reach:
            # 2. Moving, where the reference moves: a candidate covering less than half its distance is dropped
            # before the corridor below. One standing where it is ends where it starts, and from a standstill
            # beside the route, facing away from it, that is the end point nearest the route: the 1 m corridor
            # kept it alone, every cycle (measured on `ramp` with cross's row: 12 m before the goal, 0.8 m off
            # the route, 56° away from it — standing until the time limit). The progress filter proper (3)
            # stays after the corridor: first, it let the plan leave the route where no candidate of the
            # reference's length ends on it (measured on `ramp`: mean deviation 0.19–1.14 m → 0.57–1.47 m
            # over the seven planners).
            alive = _prefer(alive, cands.length_m >= MOVING_SHARE * ref_distance)
        if goal_in_reach:
            # 2a. The goal is within reach: the end point within GOAL_CORRIDOR_M of the route first (the corridor
            # step 4, narrowed). Before the finish line, because a candidate that turns away from the goal never
            # crosses its line: with the line first, at speed, where every candidate on the route would cross it
            # within the horizon, only those leaving the route were kept (measured on `undulate`: 16 m off at
            # 22 m to go, the vehicle then stood 5 m beside the goal, short of the line, until the time limit).
            alive = _corridor(alive, end_off, min(self.corridor_m, GOAL_CORRIDOR_M))
            # 2b. The plan must not run past it — no point beyond the
            # finish line (through the goal, across the route's last direction) by more than GOAL_TOLERANCE_M.
            # Without it a stop chosen too late overran the goal, and one "re-started" a little faster each
            # step never ended (measured).
            # Where every candidate crosses it (a stop chosen too late, or the goal already passed), the ones
            # that cross it least: the stop is never given up (standing past the line beside the goal, the
            # turn on the spot first faces the goal: GOAL_REACHED_M).
            past = ((cands.x_m - goal[0]) * finish[0] + (cands.y_m - goal[1]) * finish[1]).max(axis=1)
            alive = _prefer(alive, past <= max(GOAL_TOLERANCE_M, np.min(past[alive], initial=np.inf)))
        if stopping:
            # 3. … as close to the goal as any of those stops stands (within GOAL_TOLERANCE_M of the closest).
            to_goal = np.hypot(cands.at_point("x_m", -1) - goal[0], cands.at_point("y_m", -1) - goal[1])
            alive = _prefer(alive, to_goal <= np.min(to_goal[alive], initial=np.inf) + GOAL_TOLERANCE_M)
        else:
            # 3. Progress: cover the reference's distance (within 15 % of the closest any candidate left gets).
            gap = np.abs(cands.length_m - ref_distance)
            alive = _prefer(alive, gap <= np.min(gap[alive], initial=np.inf)
                            + PROGRESS_TOLERANCE * max(ref_distance, 1.0))
        # 4. The corridor around the route for the end point (within reach of the goal: 2a, narrowed — again
        # here it would keep every survivor, the filters between only narrow).
        # Where none ends inside (the vehicle is already farther off), those that end closest to it (within
        # CORRIDOR_SLACK_M of the closest), so the plan always heads back — not wherever the costs like.
        if not goal_in_reach:
            alive = _corridor(alive, end_off, self.corridor_m)
        # The four costs (eqs. 9–14) and f = w·J (eq. 15) of the survivors (of all: cost_every_candidate);
        # a speed step at the start costs CONTINUITY_COST_PER_MPS more: without it a candidate restarting an
        # accelerating primitive at its beginning ties on flat ground every step, and the vehicle never
        # gets going (measured).
        costed = np.arange(len(cands)) if self.cost_every_candidate else np.union1d(
            np.flatnonzero(alive), spread_sample(np.flatnonzero(drivable & ~alive), self.learner_sample))
        try:
            report = evaluate_costs(cands.take(costed), layers, route, self.cost_config)
        except CostInputError:
            return None
        costs = np.full((len(cands), 4), np.nan)
        costs[costed] = report.costs
        f = np.full(len(cands), np.inf)
        f[costed] = total_cost(report.costs, self.weights) + CONTINUITY_COST_PER_MPS * start_gap[costed]
        f[~alive] = np.inf
        k = int(np.argmin(f))
        if not np.isfinite(f[k]):
            return None
        mode = ("stop" if stopping else "primitives") + ("" if start.stitched else ", from the measured state")
        self.last = PlanRecord(len(f), k, costs, f, mode, bin_, ref_distance, len(costed), cands,
                               (start.x_m, start.y_m, start.yaw_rad), now_ns, self._dt, drivable)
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
        frame). ``to_go``: the route left beyond the start's place on it. None: plan with primitives."""
        ref = self._reference
        # At the goal it never turns: with less than PIVOT_MIN_TO_GO_M of route left the direction to "6 m
        # ahead" is the direction to the goal, which swings round for a vehicle standing on it. But a vehicle
        # can reach the finish line beside the goal — every forward candidate then crosses the line at least
        # as far as standing does, and the stop's finish-line filter (step 2b) keeps it standing (measured:
        # fixed:rough on `rough` stood 0.14 m past the line, 2.28 m beside the goal, heading 33° away from the
        # route, for 98 s — outside the drive's 2 m goal radius). Farther than GOAL_REACHED_M from the goal it
        # has not arrived: it turns to face the goal (within PIVOT_GOAL_START_RAD, not the 45° the forward arcs
        # handle with more room: facing 20–40° off at 2.3 m it stood as well), and the stop's creep takes it there.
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
        # yaw and rate — still a turn, done within PIVOT_DONE_RAD: a lagging turn dropped at once left the
        # vehicle 17° short of facing the goal, and it stood (measured on `rough`, rough's row: 24° behind the
        # turn's plan on loose ground, restarted from 73° with the goal at 97°).
        turning = self._pivot is not None
        yaw, rate, accel = self._pivot.state_at(now_ns) if turning and start.stitched else (
            start.yaw_rad, float(inputs.yaw_rate_radps) if np.isfinite(inputs.yaw_rate_radps) else 0.0, 0.0)
        turn = float(np.angle(np.exp(1j * (target - yaw))))
        if abs(turn) <= (PIVOT_DONE_RAD if turning else PIVOT_GOAL_START_RAD if at_line else PIVOT_START_RAD) or \
                self._turn_rolls_beyond_the_limit(yaw - start.yaw_rad, turn, elevation):
            self._pivot = None
            return None
        self._pivot = pivot_trajectory(start.x_m, start.y_m, yaw, target, now_ns, self._dt,
                                       ref.config.horizon_s, self._pivot_limits, rate, accel)
        plan = self._pivot.trajectory
        self.last = PlanRecord(0, -1, None, None, "pivot", (-1, -1), ref_distance, 0, None,
                               (start.x_m, start.y_m, start.yaw_rad), now_ns, self._dt, None)
        self._last_plan = plan
        self._last_curvature = np.zeros(len(plan))  # standing: the next plan's primitives start straight
        return plan

    def _turn_rolls_beyond_the_limit(self, from_rad: float, turn_rad: float, elevation: np.ndarray) -> bool:
        """Whether facing any heading of the turn (every PIVOT_ROLL_STEP_RAD from ``from_rad`` on by ``turn_rad``,
        relative to the start frame's x axis) at the start point puts a half gauge across M_h steeper than the
        roll limit and than it stands at now — the primitives' roll filter, for a turn: on a side slope the
        roll changes with the heading."""
        steps = max(int(np.ceil(abs(turn_rad) / PIVOT_ROLL_STEP_RAD)), 1)
        heading = from_rad + np.linspace(0.0, turn_rad, steps + 1)
        at_start = np.zeros_like(heading)
        roll = half_gauge_cross_slope(elevation, track_samplers(self._geometry, at_start, at_start, heading,
                                                                 self._track_gauge_m), self._track_gauge_m)
        # beyond the limit and beyond the roll it stands at now: a turn out of a roll is allowed
        return bool(roll[1:].max() > max(self._max_cross_slope, roll[0]))

    def _start_state(self, inputs: PlannerInputs, now_ns: int) -> "StartState":
        """Where the plan starts: the previous plan at this time (stitching), or the measured state.

        Stitching, as production planners do (Apollo's trajectory stitcher): while the vehicle is within
        STITCH_POSITION_M / STITCH_HEADING_RAD / CONTINUE_TOLERANCE_MPS of the previous plan, the new plan
        starts at that plan's pose, speed and curvature now. Re-planning from the measured state instead
        removes the tracker's feedback — each plan starts exactly at the vehicle, so the tracking error
        is always zero — and a tracked vehicle that under-steers on loose ground is then never corrected
        (measured on `cross`: commanded κ = 0.1 /m for 4 s, yaw unchanged, off the route). It also
        restarts every 0.1 s from a standstill primitive (never gets going) and follows every yaw-rate
        spike of a slipping track into a hard-turning bin (both measured). Farther off, the plan restarts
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
            # picked from it holds only candidates turning hard that way (measured on `rough`: 17 m off
            # the route in one plan).
            return StartState(inputs.x_m, inputs.y_m, inputs.yaw_rad, max(0.0, float(inputs.speed_mps)),
                              planned.curvature_per_m, False)
        return planned

    def _goal_in(self, start: "StartState") -> tuple[np.ndarray, np.ndarray]:
        """The route's end and its direction of travel there, in the start frame."""
        c, s = np.cos(start.yaw_rad), np.sin(start.yaw_rad)
        to_start = lambda v: np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1]])  # noqa: E731
        end = self._reference.xy[-1]
        direction = end - self._reference.xy[-2]
        return to_start(end - (start.x_m, start.y_m)), to_start(direction / np.linalg.norm(direction))

    def _layers_at(self, start: "StartState", inputs: PlannerInputs, stack):
        """The cost layers in the frame of the plan's start pose, where the candidates start. A map stack
        is built in the ego frame of the last LiDAR revolution, up to ~0.1 s ago (0.5 m at 5 m/s), and the
        start may be the stitched pose: where the two differ, M_h and M_r are resampled into the start's
        frame (planning/costs/layer_warp.py). Layers without an ego pose are taken to be in the measured
        ego's frame."""
        if stack is None:
            return self._flat
        e = getattr(stack, "ego", None)
        built = (float(e.position_m[0]), float(e.position_m[1]), float(e.yaw_rad)) if e is not None else (
            inputs.x_m, inputs.y_m, inputs.yaw_rad)
        now = (start.x_m, start.y_m, start.yaw_rad)
        dx, dy, dyaw = relative_pose(built, now)
        if np.hypot(dx, dy) < SAME_POSE_M and abs(dyaw) < SAME_POSE_RAD:
            return stack
        return layers_in_current_frame(stack, built, now)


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


def _corridor(alive: np.ndarray, end_offset_m: np.ndarray, corridor_m: float) -> np.ndarray:
    """The candidates ending within ``corridor_m`` of the route — or, where none does, within
    CORRIDOR_SLACK_M of the closest (the plan always heads back)."""
    closest = np.min(end_offset_m[alive], initial=np.inf)
    return _prefer(alive, end_offset_m <= max(corridor_m, closest + CORRIDOR_SLACK_M))


def _prefer(alive: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The candidates still ``alive`` and in ``keep`` — unless that would rule out all that are left."""
    both = alive & keep
    return both if both.any() else alive


def distance_to_polyline(polyline: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance of each point (n × 2) to the polyline (k × 2)."""
    a, b = polyline[:-1][None, :, :], polyline[1:][None, :, :]
    ab = b - a
    p = points[:, None, :]
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0.0, 1.0)
    return np.min(np.linalg.norm(a + t[..., None] * ab - p, axis=2), axis=1)
