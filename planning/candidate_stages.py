"""The primitive planner's selection as a sequence of named stages over the candidates of one plan, in the
manner of Nav2's critics: each stage reads the candidates' geometry and the plan's context and narrows the
set that the costs (eq. 15) then choose from.

Every stage *prefers*: it keeps the candidates it accepts unless none of those is left, so a plan always
exists while any candidate is drivable. The roll limit alone is hard: where no candidate is within it, only
the least-rolling ones are left (``within_roll_limit``). No stage reads a cost, and with fixed-scale normalisation a
candidate's costs do not depend on the others, so the four costs are computed for the survivors only.

The stages, in their order (docs/primitive_planner.md says why each exists and what it prevents):

1. ``drivable`` — starts near the start state's speed, and no track straddles a cross slope beyond the
   roll limit (beyond the paper: J_h sees only the slope along the path), read on M_h and, near the
   vehicle where M_h is blind, on the ground plane of the measured attitude;
2. ``stop`` — where the reference stands at the goal within the horizon: the plan ends standing and never
   runs faster than now (or than a creep, from a crawl short of the goal);
3. ``keep_moving`` — moving, with the goal within reach: at least half the reference's distance;
4. ``goal`` — the goal within reach: the end point near the route, and nothing past the finish line;
5. ``progress`` — stopping: as close to the goal as the closest stop; moving: the reference's distance;
6. ``corridor`` — the goal not yet in reach: the end point within the corridor around the route.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from planning.costs.cost_matrix import total_cost
from planning.costs.prepared_candidates import PreparedCandidates
from planning.ground_plane import cross_slope_turning

START_SPEED_TOLERANCE_MPS = 0.5  # candidates start within half a speed bin of the start speed (the clusters' filter)
PROGRESS_TOLERANCE = 0.15  # candidates within 15 % of the reference distance (of the closest any gets)
MOVING_SHARE = 0.5  # within reach of the goal, before the corridor: at least half the reference distance
STANDING_MPS = 0.05  # a candidate ending slower than this ends standing
STOP_SPEED_MARGIN_MPS = 0.1  # a stopping plan never runs faster than the start speed + this …
STOP_CREEP_MPS = 1.0  # … or than this + the margin where the start is slower (standing short of the goal)
GOAL_TOLERANCE_M = 0.5  # finish line overrun allowed; stopping: within this of the closest stop to the goal
CORRIDOR_SLACK_M = 1.0  # outside the corridor: candidates ending within this of the closest to the route
GOAL_CORRIDOR_M = 1.0  # the corridor once the goal is within reach: a stop cannot move sideways onto the goal
NEAR_FIELD_M = 5.0  # the LiDAR's blind ground around the vehicle (an HDL-64E 2 m up sees the ground from ~4.3 m)
ROLL_FALLBACK_SLACK = 0.01  # none within the roll limit: keep those within this (tangent, ~0.5°) of the least roll


@dataclass(frozen=True)
class StageContext:
    """What the stages of one plan read, in the frame of the plan's start pose."""

    candidates: PreparedCandidates
    start_speed_mps: float
    elevation_m: np.ndarray  # M_h in the start frame (the roll limit samples it under the tracks)
    max_cross_slope: float  # tan(roll limit)
    reference_distance_m: float  # the distance the route planner's reference covers over the horizon
    stopping: bool  # the reference ends standing (at the goal) within the horizon
    goal_in_reach: bool  # the route left is shorter than the longest candidate
    goal_xy_m: np.ndarray  # the route's end (2,)
    finish_direction: np.ndarray  # the route's last direction of travel, unit (2,)
    end_offset_m: np.ndarray  # (m,) each candidate's end point's distance to the route (NaN: not measured, selection "costs")
    corridor_m: float
    roll_rad: float = 0.0  # the measured attitude (the ground plane under the vehicle: planning/ground_plane.py)
    pitch_rad: float = 0.0
    measured_heading_rad: float = 0.0  # the heading it was measured at, in the start frame (0 unless stitched)

    @cached_property
    def cross_slopes(self) -> np.ndarray:
        """(m, points) the cross slope (dz per metre across the tracks: the roll's tangent, on level heading) at
        every SIDE_STEP-th point of each candidate: the half gauges
        across M_h (planning/costs/prepared_candidates.py) and, within NEAR_FIELD_M of the start, where the
        LiDAR sees no ground and M_h is filled from coarser cells, the ground plane the measured attitude
        gives, at the point's heading (planning/ground_plane.py) — whichever is steeper."""
        c = self.candidates
        on_map = c.cross_slopes(self.elevation_m)
        if self.roll_rad == 0.0 and self.pitch_rad == 0.0:
            return on_map
        x, y, theta = (c.at_points(f, c.side_points) for f in ("x_m", "y_m", "theta_rad"))
        on_plane = cross_slope_turning(self.roll_rad, self.pitch_rad, theta - self.measured_heading_rad)
        return np.maximum(on_map, np.where(np.hypot(x, y) <= NEAR_FIELD_M, on_plane, 0.0))

    @property
    def beyond_now(self) -> bool:
        """The vehicle's own attitude is beyond the roll limit: the plane's cross slope at the measured heading."""
        return float(cross_slope_turning(self.roll_rad, self.pitch_rad, 0.0)) > self.max_cross_slope

    @cached_property
    def start_gap_mps(self) -> np.ndarray:
        """(m,) |v(t = 0) − start speed| of each candidate (also the continuity cost's argument): computed
        once per plan, read by the drivable stage and by the cost stage."""
        return np.abs(self.candidates.at_point("speed_mps", 0) - self.start_speed_mps)


Stage = Callable[[np.ndarray, StageContext], np.ndarray]


def prefer(alive: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The candidates still ``alive`` and in ``keep`` — unless that would rule out all that are left."""
    both = alive & keep
    return both if both.any() else alive


def within_of_best(alive: np.ndarray, value: np.ndarray, slack: float) -> np.ndarray:
    """The alive candidates whose ``value`` is within ``slack`` of the least any alive one has."""
    return prefer(alive, value <= np.min(value[alive], initial=np.inf) + slack)


def drivable(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """Drivable now: the start speed within START_SPEED_TOLERANCE_MPS of the closest (the tracker and
    ruckig absorb the step), then the roll limit under the two tracks — on M_h, and near the vehicle also on the
    ground plane of its measured attitude (``StageContext.cross_slopes``) — as a hard filter that, where the
    attitude itself is beyond the limit, keeps the least-rolling that stop (``within_roll_limit``)."""
    alive = within_of_best(alive, ctx.start_gap_mps, START_SPEED_TOLERANCE_MPS)
    stopping = ctx.candidates.at_point("speed_mps", -1) < STANDING_MPS if ctx.beyond_now else None
    return within_roll_limit(alive, ctx.cross_slopes, ctx.max_cross_slope, stopping)


def within_roll_limit(alive: np.ndarray, cross_slopes: np.ndarray, limit: float,
                      stopping: np.ndarray | None = None) -> np.ndarray:
    """The roll limit as a hard filter on ``cross_slopes`` ((m, points), tangents of the roll): the alive
    candidates whose largest roll is within ``limit``. Where none is — the vehicle already stands beyond the
    limit, or every way on leads beyond it — not all of them, as a preferring stage would keep, but those
    whose largest roll is least (within ROLL_FALLBACK_SLACK), and of those the ones rolling least on average
    (within ROLL_FALLBACK_SLACK / 10): every candidate starts at the start pose's roll, so the largest alone
    ties a creep on across the slope with a turn out of it, and re-planned every 0.1 s a creep ratchets the
    vehicle deeper (a DEM route forced onto a 22° side slope crept to 16.3°; with the preferring stage it
    drove to 18.6°). ``stopping`` ((m,) bool, where the vehicle's own attitude is beyond the limit now): of the
    least-rolling, those that end standing, where any does — at speed, turning out along the slope took a drive
    from 15° to 19.3° of roll in 2.5 s; a stop ends the roll's growth, and standing, the turn on the spot
    turns out of it."""
    largest = cross_slopes.max(axis=1)
    inside = alive & (largest <= limit)
    if inside.any():
        return inside
    least = within_of_best(alive, largest, ROLL_FALLBACK_SLACK)
    if stopping is not None:
        least = prefer(least, stopping)
    return within_of_best(least, cross_slopes.mean(axis=1), ROLL_FALLBACK_SLACK / 10.0)


def stop(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """Stopping: the plan ends standing, and never runs faster than the start speed (or than
    STOP_CREEP_MPS from a crawl) plus STOP_SPEED_MARGIN_MPS. Before the goal's corridor and finish line,
    which only choose among such stops."""
    if not ctx.stopping:
        return alive
    c = ctx.candidates
    alive = prefer(alive, c.at_point("speed_mps", -1) < STANDING_MPS)
    return prefer(alive, c.speed_mps.max(axis=1) <= max(ctx.start_speed_mps, STOP_CREEP_MPS) + STOP_SPEED_MARGIN_MPS)


def keep_moving(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """Moving with the goal within reach: at least MOVING_SHARE of the reference distance, before the
    goal's narrow corridor (which alone would keep a candidate standing where it is)."""
    if ctx.stopping or not ctx.goal_in_reach:
        return alive
    return prefer(alive, ctx.candidates.length_m >= MOVING_SHARE * ctx.reference_distance_m)


def goal(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """The goal within reach: the end point within GOAL_CORRIDOR_M of the route (or the closest), then no
    point beyond the finish line (through the goal, across the route's last direction) by more than
    GOAL_TOLERANCE_M — where every candidate crosses it, those that cross it least."""
    if not ctx.goal_in_reach:
        return alive
    alive = corridor_within(alive, ctx.end_offset_m, min(ctx.corridor_m, GOAL_CORRIDOR_M))
    c, g, d = ctx.candidates, ctx.goal_xy_m, ctx.finish_direction
    past = ((c.x_m - g[0]) * d[0] + (c.y_m - g[1]) * d[1]).max(axis=1)
    return prefer(alive, past <= max(GOAL_TOLERANCE_M, np.min(past[alive], initial=np.inf)))


def progress(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """Stopping: within GOAL_TOLERANCE_M of the stop closest to the goal. Moving: the reference's distance,
    within PROGRESS_TOLERANCE of it (of at least 1 m) of the closest (none of the four costs rewards
    progress, so without it standing would always win)."""
    c = ctx.candidates
    if ctx.stopping:
        to_goal = np.hypot(c.at_point("x_m", -1) - ctx.goal_xy_m[0], c.at_point("y_m", -1) - ctx.goal_xy_m[1])
        return within_of_best(alive, to_goal, GOAL_TOLERANCE_M)
    gap = np.abs(c.length_m - ctx.reference_distance_m)
    return within_of_best(alive, gap, PROGRESS_TOLERANCE * max(ctx.reference_distance_m, 1.0))


def corridor(alive: np.ndarray, ctx: StageContext) -> np.ndarray:
    """The goal not yet in reach: the end point within the corridor around the route (within reach, the
    goal stage's narrower corridor has done this)."""
    if ctx.goal_in_reach:
        return alive
    return corridor_within(alive, ctx.end_offset_m, ctx.corridor_m)


def corridor_within(alive: np.ndarray, end_offset_m: np.ndarray, corridor_m: float) -> np.ndarray:
    """The candidates ending within ``corridor_m`` of the route — or, where none does, within
    CORRIDOR_SLACK_M of the closest (the plan always heads back)."""
    closest = np.min(end_offset_m[alive], initial=np.inf)
    return prefer(alive, end_offset_m <= max(corridor_m, closest + CORRIDOR_SLACK_M))


# The order matters: each stage chooses among what the ones before it kept.
STAGES: tuple[tuple[str, Stage], ...] = (("drivable", drivable), ("stop", stop), ("keep_moving", keep_moving),
                                         ("goal", goal), ("progress", progress), ("corridor", corridor))


def run_stages(alive: np.ndarray, ctx: StageContext) -> tuple[np.ndarray, np.ndarray]:
    """(drivable, selectable): the candidates the ``drivable`` stage keeps, and those every stage keeps."""
    drivable_rows = alive = drivable(alive, ctx)
    for _, stage in STAGES[1:]:
        alive = stage(alive, ctx)
    return drivable_rows.copy(), alive


CONTINUITY_COST_PER_MPS = 0.5  # normalised cost units (the four J are O(1)) per m/s of speed step at the start


@dataclass(frozen=True)
class CostChoice:
    """The cost stage's outcome: the chosen row (−1: none selectable), every row's four normalised costs
    (NaN where not costed) and f (+inf where not selectable), and the rows that were costed."""

    chosen: int
    costs: np.ndarray  # (m, 4)
    total: np.ndarray  # (m,)
    costed: np.ndarray  # row indices


def least_cost(alive: np.ndarray, ctx: StageContext, costs_of: Callable[[np.ndarray], np.ndarray],
               weights: np.ndarray, costed: np.ndarray) -> CostChoice:
    """The cost stage: f = w·J / Σw (eq. 15) of the ``costed`` rows (``costs_of`` gives their (k, 4)
    normalised J, eqs. 9–14), plus CONTINUITY_COST_PER_MPS per m/s of speed step at the start (so that a
    candidate restarting an accelerating primitive at its beginning does not tie on flat ground), and
    its argmin among the ``alive`` ones."""
    n = len(ctx.candidates)
    report_costs = costs_of(costed)
    costs = np.full((n, 4), np.nan)
    costs[costed] = report_costs
    total = np.full(n, np.inf)
    total[costed] = total_cost(report_costs, weights) + CONTINUITY_COST_PER_MPS * ctx.start_gap_mps[costed]
    total[~alive] = np.inf
    k = int(np.argmin(total))
    return CostChoice(k if np.isfinite(total[k]) else -1, costs, total, costed)
