"""The primitive planner: feasible plans from the shipped library, starting at the ego, making progress."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from foundation.vehicle_config import VehicleLimits
from perception.grid_geometry import GridGeometry
from perception.map_config import GridConfig
from planning.costs import CostLayers
from planning.paper_weights import PAPER_WEIGHTS
from planning.planner import PlannerInputs
from planning.primitive_planner import PrimitivePlanner
from planning.primitives.library import PrimitiveLibrary, default_library_path

ROUTE = np.array([[0.0, 0.0], [300.0, 0.0]])


@pytest.fixture(scope="module")
def shared():
    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    planner = PrimitivePlanner(lib, ROUTE, weights=PAPER_WEIGHTS["base"])
    return lib, planner.clusters


def _planner(shared, route=ROUTE, **kw) -> PrimitivePlanner:
    lib, clusters = shared
    return PrimitivePlanner(lib, route, weights=PAPER_WEIGHTS["base"], clusters=clusters, **kw)


def _drive(planner, x, y, yaw, v, steps, stop_within_m=None):
    """Ideal tracking: each plan is followed exactly for 0.1 s, then the next one starts there."""
    for k in range(steps):
        plan = planner.plan(PlannerInputs(x, y, yaw, v), k * 100_000_000)
        assert plan is not None and plan.problem(VehicleLimits()) is None
        assert plan.t_s[0] == 0.0 and abs(plan.x_m[0] - x) < 1e-6 and abs(plan.y_m[0] - y) < 1e-6  # at the ego
        x, y, yaw, v = (float(np.interp(0.1, plan.t_s, a)) for a in (plan.x_m, plan.y_m, plan.yaw_rad, plan.speed_mps))
        yield k, x, y, yaw, v


def test_replanning_from_standstill_accelerates_along_the_route(shared):
    # Re-plan every 0.1 s from where the last plan put the vehicle 0.1 s later (ideal tracking):
    # the speed must build up (continuity), not restart from a standstill primitive each time.
    p = _planner(shared)
    speeds = [v for _, _, _, _, v in _drive(p, 5.0, 0.0, 0.0, 0.0, 40)]  # 4 s
    assert np.all(np.diff(speeds) >= -1e-9)  # never slows down on a straight, flat, empty route
    # The jerk-limited library reaches 1 m/s bins one per ~1.3 s: after 4 s well above 2 m/s.
    assert speeds[-1] >= 2.0 and p.last.mode == "primitives"


def test_engaged_mid_route_the_first_plan_drives_on_along_it(shared):
    # Standing 150 m along a 300 m route, facing along it (engaged there, or the service restarted): the
    # reference must find the vehicle where it is on the first plan. Searching 20 m per plan from the route's
    # start, the first 7 plans aimed at the route 6 m past s = 20 … 140 m — behind the vehicle — and the first
    # turned it on the spot to face back towards the start.
    p = _planner(shared)
    plan = p.plan(PlannerInputs(150.0, 0.0, 0.0, 0.0), 0)
    assert p.last.mode == "primitives, from the measured state"  # not "pivot"
    assert plan.x_m[-1] > 150.0 and np.abs(plan.yaw_rad).max() < np.deg2rad(5.0)  # on along the route


def test_stops_on_the_goal_from_beside_the_route_with_primitives(shared):
    # 2.5 m left of an 80 m route, standing: it drives, converges (a lateral shift once cruising) and stops
    # on the goal — the stop is the library's decelerate/stop chain from wherever the vehicle is (the route
    # planner's stop started on the route, which a tracker refuses from > 5 m off it), chosen early enough
    # not to pass the finish line through the goal.
    goal = np.array([80.0, 0.0])
    p = _planner(shared, np.array([[0.0, 0.0], goal]))
    modes, track = set(), []
    for k, x, y, yaw, v in _drive(p, 0.0, 2.5, 0.0, 0.0, 500):
        modes.add(p.last.mode.split(",")[0])  # the first plan is ", from the measured state"
        track.append((k, x, y, v))
        if v < 1e-3 and k > 10:
            break
    k, x, y, v = track[-1]
    assert modes == {"primitives", "stop"}
    assert np.hypot(x - goal[0], y - goal[1]) < 2.0 and v < 1e-3  # the demo's goal radius: 2 m
    assert x <= goal[0] + 0.5  # never past the finish line by more than GOAL_TOLERANCE_M
    assert max(abs(y) for _, x_, y, _ in track if x_ > 50.0) < 1.0  # on the route for the last 30 m
    assert k < 400  # 80 m at up to 5 m/s and a 0.8 m/s² stop: well under 40 s


def _patch_stack(ego_x: float, patch_world_x: float):
    """Layers with a rough, raised patch 4 m long across y ∈ [−2, 2] at world x ∈ [patch_x, patch_x + 4),
    built at the ego (ego_x, 0), heading +x."""
    g = GridGeometry.from_config(GridConfig())
    x, y = g.centres_xy
    patch = (x + ego_x >= patch_world_x) & (x + ego_x < patch_world_x + 4.0) & (np.abs(y) < 2.0)
    return CostLayers(g, 0.3 * patch, 0.02 * patch, built_at=(ego_x, 0.0, 0.0))


def test_a_map_stack_from_an_earlier_pose_is_read_in_its_own_frame(shared):
    # The same world (patch at x = 20 m) mapped from x = 0 (a revolution ago) and from x = 5 (now, the ego):
    # the costs of the candidates starting at x = 5 must be the same from both (5 m = 10 whole cells, so the
    # bilinear samples agree to rounding); read without the shift, the old stack's patch would sit 5 m late.
    now = PlannerInputs(5.0, 0.0, 0.0, 4.0)
    costs = []
    for stack_x in (0.0, 5.0):
        p = _planner(shared, cost_every_candidate=True)  # the costs of all m candidates, not only the survivors
        assert p.plan(now.with_maps(_patch_stack(stack_x, 20.0)), 0) is not None
        costs.append(p.last.costs)
    np.testing.assert_allclose(costs[0], costs[1], rtol=1e-9, atol=1e-12)
    assert np.max(costs[1][:, 1]) > 0.5  # some candidates cross the patch: J_r = 0.02 m² × share / 0.01 m²
    p = _planner(shared, cost_every_candidate=True)
    stale = replace(_patch_stack(0.0, 20.0), built_at=(5.0, 0.0, 0.0))  # mislabelled: read as built now
    assert stale.built_at == (5.0, 0.0, 0.0) and p.plan(now.with_maps(stale), 0) is not None
    assert not np.allclose(p.last.costs[:, 1], costs[1][:, 1])  # the patch 5 m off: other roughness costs


def test_plans_stitch_to_the_previous_plan_and_restart_from_the_vehicle_when_far_off(shared):
    p = _planner(shared)
    first = p.plan(PlannerInputs(5.0, 0.0, 0.0, 3.0), 0)
    assert p.last.mode.endswith("from the measured state")
    # 0.1 s later the vehicle is 0.4 m right of where the plan put it: the next plan starts on the
    # previous one (its pose at t = 0.1 s), so the tracker sees the 0.4 m error and corrects it
    x1, y1 = float(np.interp(0.1, first.t_s, first.x_m)), float(np.interp(0.1, first.t_s, first.y_m))
    second = p.plan(PlannerInputs(x1, y1 - 0.4, 0.0, 3.0), 100_000_000)
    assert p.last.mode == "primitives"
    assert abs(second.x_m[0] - x1) < 1e-9 and abs(second.y_m[0] - y1) < 1e-9
    # 1.5 m off (> STITCH_POSITION_M = 1 m): the plan restarts at the vehicle
    x2, y2 = float(np.interp(0.1, second.t_s, second.x_m)), float(np.interp(0.1, second.t_s, second.y_m))
    third = p.plan(PlannerInputs(x2, y2 - 1.5, 0.0, 3.0), 200_000_000)
    assert p.last.mode.endswith("from the measured state")
    assert abs(third.x_m[0] - x2) < 1e-9 and abs(third.y_m[0] - (y2 - 1.5)) < 1e-9


def test_no_plan_along_a_side_slope_steeper_than_the_roll_limit(shared):
    # Flat for y < 2 m, then a 0.5 rise over run across (26.6° of roll for a vehicle driving along x); the
    # route runs along y = 4 m, on the slope, so the deviation cost pulls the plan up there. Candidates
    # whose tracks (±1 m) straddle the slope by Δh/2 m > tan 15° = 0.268 are ruled out: ending at y = 4
    # they sit at 0.5 · (5 − 2) − 0.5 · (3 − 2) = 1.0 over 2 m → 0.5 (26.6°).
    g = GridGeometry.from_config(GridConfig())
    _, yc = g.centres_xy
    layers = CostLayers(g, 0.5 * np.maximum(yc - 2.0, 0.0), np.zeros(g.shape))
    route = np.array([[-50.0, 4.0], [300.0, 4.0]])
    ends = {}
    for limit in (15.0, 90.0):
        lib, clusters = shared
        p = PrimitivePlanner(lib, route, weights=PAPER_WEIGHTS["long_curve"], clusters=clusters, max_roll_deg=limit)
        plan = p.plan(PlannerInputs(0.0, 0.0, 0.0, 4.0).with_maps(layers), 0)
        ends[limit] = float(plan.y_m[-1])
    assert ends[90.0] > 3.0  # no limit: onto the route, on the slope
    # with the limit: the tracks' cross slope ≤ 0.268 → the left track at most 0.268·2/0.5 + 2 ≈ 3.07 m … so
    # the centre stays below ≈ 2.1 m
    assert ends[15.0] < 2.2


def test_costing_only_the_filters_survivors_chooses_what_costing_all_would(shared):
    # The filters read no cost and a candidate's fixed-scale costs do not depend on the others, so costing
    # only the survivors must choose exactly the candidate that costing all m chooses — checked over 30
    # re-plans past a rough, raised patch (J_h and J_r matter there), stitched as in the loop.
    fast, full = _planner(shared), _planner(shared, cost_every_candidate=True)
    x, y, yaw, v = 5.0, 0.5, 0.0, 3.0
    for k in range(30):
        stack = _patch_stack(x, 20.0)
        a = fast.plan(PlannerInputs(x, y, yaw, v).with_maps(stack), k * 100_000_000)
        b = full.plan(PlannerInputs(x, y, yaw, v).with_maps(stack), k * 100_000_000)
        assert fast.last.chosen == full.last.chosen and fast.last.candidates == full.last.candidates
        np.testing.assert_array_equal(a.x_m, b.x_m)
        np.testing.assert_allclose(fast.last.costs[fast.last.chosen], full.last.costs[full.last.chosen], rtol=1e-12)
        assert full.last.costed == full.last.candidates and fast.last.costed < 0.5 * fast.last.candidates
        x, y, yaw, v = (float(np.interp(0.1, a.t_s, q)) for q in (a.x_m, a.y_m, a.yaw_rad, a.speed_mps))
    # The rows not costed read NaN in the record, the chosen one is finite.
    assert np.isnan(fast.last.costs).any() and np.isfinite(fast.last.costs[fast.last.chosen]).all()


def test_standing_short_of_the_goal_it_creeps_on_to_it(shared):
    # Standing 4 m short of the goal (beyond the demo's 2 m goal radius): the reference stands at the goal,
    # so the plan must stop — at the goal, creeping there at ≤ STOP_CREEP_MPS + margin = 1.1 m/s, not
    # standing where it is (which a cap at the start speed + 0.1 m/s left as the only choice).
    goal = np.array([80.0, 0.0])
    p = _planner(shared, np.array([[0.0, 0.0], goal]))
    track = [(x, v) for _, x, _, _, v in _drive(p, 76.0, 0.0, 0.0, 0.0, 150)]
    assert p.last.mode.startswith("stop")
    assert max(v for _, v in track) <= 1.1 + 1e-9
    assert abs(track[-1][0] - goal[0]) < 1.0 and track[-1][1] < 1e-3  # within 1 m of the goal, standing


BESIDE_THE_GOAL = [
    # 4 m short of the goal and 3 m beside the route, facing along it: the straight creep (3 m) ends at (79, −3);
    # the goal is then atan2(3, 1) = 71.6° off the nose (> 45°): a turn on the spot, then a creep of 3.16 m
    (76.0, -3.0, 0.0, True),
    # where `undulate` (a smoothed learner, seed 3) stood after its stop had swerved: 2.5 m short, 6.8 m beside,
    # nose 58° left, the goal atan2(6.8, 2.5) = 69.8° — within 45°, so it creeps at once, curving with the
    # curvature the turn left (the tracking here is ideal)
    (77.5, -6.8, float(np.deg2rad(58.0)), False),
]


@pytest.mark.parametrize("x, y, yaw, pivots", BESIDE_THE_GOAL)
def test_standing_beside_the_route_short_of_the_goal_it_creeps_and_turns_until_it_stands_on_it(shared, x, y, yaw,
                                                                                                pivots):
    # Farther beside the route than a creep reaches (2.7–3.0 m from a standstill, straight), the 1 m end-point
    # corridor came before the stop's own filters and kept only candidates that stand first and then run onto
    # the route, at up to 3 m/s, ending at speed. Re-planned from their standing start every cycle, the vehicle
    # never moved: (76, −3) stood 400 cycles (40 s) where it was, and `undulate` stood 6.8 m beside its goal
    # for 100 s. The stop's filters (end standing, ≤ 1.1 m/s) come first now: it creeps, and turns on the spot
    # where the goal is more than 45° off its nose.
    goal = np.array([80.0, 0.0])
    p = _planner(shared, np.array([[0.0, 0.0], goal]), stitch=True)
    p.weights = np.array([0.27, 0.30, 0.12, 0.30])  # the learner's weights there (w_h, w_r, w_Γ, w_s)
    modes, track, turning = _drive_with_modes(p, (x, y, yaw), 300, goal)
    assert all(m.startswith("stop") or m == "pivot" for m in modes)  # within reach of the goal throughout
    assert (len(turning) > 0) == pivots
    assert max(v for *_, v in track) <= 1.1 + 1e-9  # the creep's cap: STOP_CREEP_MPS + STOP_SPEED_MARGIN_MPS
    xe, ye, _, ve = track[-1]
    # standing within the demo's 2 m goal radius (measured 0.26 and 1.17 m), no farther past the line than 0.5 m
    assert np.hypot(xe - goal[0], ye - goal[1]) < 2.0 and ve < 1e-3 and len(track) < 300
    assert xe <= goal[0] + 0.5


def test_the_corridor_narrows_to_1_m_once_the_goal_is_within_reach(shared):
    # Smoothness only (w_Γ = 0, as the weight learner can end up), cruising at 2 m/s 2 m beside the route:
    # far from the goal the smoothest plan (straight on, J_s = 0) ends 2 m off the route, inside the 3 m
    # corridor; within reach of the goal the end point must lie within 1 m of the route (a stop cannot move
    # sideways onto the goal: measured on `cross`, a stop 2.1 m beside it, outside the 2 m goal radius).
    lib, clusters = shared
    far = PrimitivePlanner(lib, np.array([[0.0, 0.0], [300.0, 0.0]]), weights=(0.0, 0.0, 0.0, 1.0), clusters=clusters)
    plan = far.plan(PlannerInputs(10.0, 2.0, 0.0, 2.0), 0)
    assert abs(plan.y_m[-1] - 2.0) < 0.3  # straight on, ~2 m off the route
    near = PrimitivePlanner(lib, np.array([[0.0, 0.0], [80.0, 0.0]]), weights=(0.0, 0.0, 0.0, 1.0), clusters=clusters)
    assert abs(near.plan(PlannerInputs(50.0, 2.0, 0.0, 2.0), 0).y_m[-1] - 2.0) < 0.3  # 30 m out: not yet
    plan = near.plan(PlannerInputs(66.0, 2.0, 0.0, 2.0), 0)  # 14 m before the goal: within the horizon's reach
    assert abs(plan.y_m[-1]) <= 1.0


def test_near_the_goal_at_speed_the_plan_stays_on_the_route_rather_than_turning_away_from_the_line(shared):
    # 22 m before the goal at 5 m/s on a flat, straight route: the reference is not yet standing within the
    # horizon, and every candidate of the bin that stays on the route runs past the finish line within its
    # 6 s (≥ 22.5 m). With the finish line filtered first, only candidates turning away from the goal were
    # left (they never cross its line) — the plan ended 9.3 m beside the route, for every weight row
    # (measured on `undulate`: the vehicle then stood 5 m beside the goal until the time limit). The end
    # point's corridor comes first now: the plan stays on the route (the next plans brake onto the goal).
    lib, clusters = shared
    route = np.array([[0.0, 0.0], [100.0, 0.0]])
    for row in ("base", "long_curve", "undulate"):
        planner = PrimitivePlanner(lib, route, weights=PAPER_WEIGHTS[row], clusters=clusters, stitch=False)
        plan = planner.plan(PlannerInputs(78.0, 0.0, 0.0, 5.0), 0)
        assert planner.last.mode.startswith("primitives")  # not yet the stop
        assert np.abs(plan.y_m).max() < 0.5, row  # on the route line (was 9.33 m off)


def test_a_stop_from_cruise_never_speeds_up_on_the_way_to_the_goal(shared):
    # Cruising at 3.4 m/s 60 m before the end of a straight route: from the first stopping plan on, the speed
    # never rises above what it was when the stop began (+ the 0.1 m/s margin) — a stop that sped up first
    # had to brake at the library's limit and overran the goal by 2.2 m in the closed loop — and it ends
    # standing within the 2 m goal radius.
    goal = np.array([300.0, 160.0])
    p = _planner(shared, np.array([[20.0, 160.0], goal]))
    entry, speeds = None, []
    for k, x, y, yaw, v in _drive(p, 240.0, 160.0, 0.0, 3.4, 400):
        if p.last.mode.startswith("stop"):
            entry = v if entry is None else entry
            speeds.append(v)
        if v < 1e-3 and k > 10:
            break
    assert entry is not None and max(speeds) <= entry + 0.1 + 1e-9
    assert np.hypot(x - goal[0], y - goal[1]) < 2.0 and v < 1e-3


def _drive_with_modes(planner, pose, steps, stop_at_goal=None):
    """_drive from standing at ``pose``: each plan's mode, the (x, y, yaw, v) after it, and those of the turns
    on the spot; ends early standing within the demo's 2 m of ``stop_at_goal`` (after the first 4 s)."""
    modes, track = [], []
    for k, x, y, yaw, v in _drive(planner, *pose, 0.0, steps):
        modes.append(planner.last.mode)
        track.append((x, y, yaw, v))
        if stop_at_goal is not None and k > 40 and v < 1e-3 and np.hypot(*(np.array([x, y]) - stop_at_goal)) < 2.0:
            break
    return modes, track, [t for t, m in zip(track, modes) if m == "pivot"]


STALL = (67.6, 0.8, 0.97)  # 12.4 m before the goal of an 80 m route, 0.8 m left of it, nose 56° left of it


def test_standing_facing_away_near_the_goal_it_turns_on_the_spot_then_drives_onto_the_goal(shared):
    # Measured on `ramp` with cross's row: standing here, every forward candidate either stood or left the
    # route (the goal lies inside both 10 m turning circles of the library's |κ| ≤ 0.1 /m), and the vehicle
    # stood until the time limit. Now: a turn on the spot to face the route 6 m ahead — (73.6, 0), at
    # atan2(−0.8, 6.0) = −0.133 rad, 1.10 rad to the right, 3.45 s at 0.5 rad/s (test_pivot_turn) — then
    # the primitives, onto the goal.
    goal = np.array([80.0, 0.0])
    p = PrimitivePlanner(shared[0], np.array([[50.0, 0.0], goal]), weights=PAPER_WEIGHTS["cross"], clusters=shared[1])
    modes, track, turning = _drive_with_modes(p, STALL, 300, goal)
    # the whole 1.10 rad would take 3.45 s; the turn ends within 5° (0.087 rad) of it, ~0.6 s earlier on the
    # ramp-down (from 0.5 rad/s at 0.5 rad/s², ~0.09 rad take ~0.6 s): ~28 plans of 0.1 s, each re-planned
    assert modes[0] == "pivot" and 25 <= len(turning) <= 32
    assert all(abs(x - STALL[0]) < 1e-9 and abs(y - STALL[1]) < 1e-9 for x, y, _, _ in turning)  # on the spot
    assert turning[-1][2] == pytest.approx(-0.133, abs=np.deg2rad(6.0))  # facing the route 6 m ahead (within 5°
    # of it when the last turn was planned, 0.1 s before)
    x, y, yaw, v = track[-1]
    assert np.hypot(x - goal[0], y - goal[1]) < 2.0 and v < 1e-3  # standing on the goal (the demo's radius)


def test_without_the_turn_it_still_moves_rather_than_stand_where_the_corridor_keeps_only_standing(shared):
    # The same start without turns on the spot: within reach of the goal the 1 m end-point corridor came
    # first, and the one candidate ending closest to the route was the one standing where it is (0.8 m off;
    # every moving one ends ≥ 1.8 m off) — chosen every cycle. Where the reference moves, candidates covering
    # less than half its distance are dropped before the corridor now: the plan moves.
    p = PrimitivePlanner(shared[0], np.array([[0.0, 0.0], [80.0, 0.0]]), weights=PAPER_WEIGHTS["cross"],
                         clusters=shared[1], pivot_turns=False, stitch=False)
    for k in range(5):  # every plan from the same measured state (stitch=False), from the first one on
        plan = p.plan(PlannerInputs(*STALL, 0.0), k * 100_000_000)
        assert p.last.mode.startswith("primitives") and plan.speed_mps.max() > 1.0  # was: 0 m/s, standing
        assert np.sum(np.hypot(np.diff(plan.x_m), np.diff(plan.y_m))) >= 0.5 * p.last.reference_distance_m


PAST_THE_LINE = (80.14, -2.28, float(np.deg2rad(-33.0)))  # 0.14 m past the finish line x = 80, 2.28 m beside the goal


def test_standing_past_the_finish_line_beside_the_goal_it_turns_to_the_goal_and_creeps_onto_it(shared):
    # Measured on `rough` with rough's row (goal (80, 50) there; here (80, 0)): the stop weaved and reached the
    # finish line 2.28 m to the right of the goal, nose 33° right of the route. Every forward candidate from
    # there crosses the line at least as far as standing does (0.14 m), so the stop's finish-line filter kept
    # standing — 98 s, outside the drive's 2 m goal radius. Now: not within GOAL_REACHED_M (1.5 m) of the goal,
    # so it has not arrived — a turn on the spot to face the goal, atan2(2.28, −0.14) = 93.5°, 126.5° to the
    # left (~5.5 s at ≤ 0.5 rad/s), then the stop's creep (≤ 1.1 m/s; from a standstill the library's
    # creeps run 2.7–3.0 m straight) to stand on it.
    goal = np.array([80.0, 0.0])
    p = PrimitivePlanner(shared[0], np.array([[0.0, 0.0], goal]), weights=PAPER_WEIGHTS["rough"], clusters=shared[1])
    modes, track, turning = _drive_with_modes(p, PAST_THE_LINE, 200)
    assert all(abs(x - PAST_THE_LINE[0]) < 1e-9 and abs(y - PAST_THE_LINE[1]) < 1e-9 for x, y, _, _ in turning)
    # 126.5° at ≤ 0.5 rad/s: ≥ 2.2 rad / 0.5 = 4.4 s of turning (44 plans), ending within 5° of 93.5°
    assert len(turning) >= 44 and turning[-1][2] == pytest.approx(np.deg2rad(93.5), abs=np.deg2rad(6.0))
    assert modes[-1].startswith("stop") and max(v for _, _, _, v in track) <= 1.1 + 1e-9  # the stop's creep
    x, y, yaw, v = track[-1]
    assert np.hypot(x - goal[0], y - goal[1]) < 0.5 and v < 1e-3  # standing on the goal: a 2.3 m creep of 2.7–3.0
    assert x <= goal[0] + 0.5  # and no farther past the finish line than GOAL_TOLERANCE_M


@pytest.mark.parametrize("off_deg, turns", [(30.0, True), (15.0, True), (5.0, False)])
def test_at_the_finish_line_beside_the_goal_it_turns_for_more_than_10_degrees(shared, off_deg, turns):
    # At the line beside the goal the forward arcs (|κ| ≤ 0.1 /m) reach ~0.3 m sideways over the 2.7–3.0 m of a
    # creep from a standstill: the 45° a turn starts for elsewhere left it standing 2.28 m from the goal facing
    # 20–40° off (measured here before). There it turns for more than PIVOT_GOAL_START_RAD = 10°.
    p = _planner(shared, np.array([[70.0, 0.0], [80.0, 0.0]]), stitch=False)
    to_goal = np.arctan2(2.28, -0.14)  # 93.5°, from (80.14, -2.28)
    p.plan(PlannerInputs(80.14, -2.28, float(to_goal - np.deg2rad(off_deg)), 0.0), 0)
    assert (p.last.mode == "pivot") == turns, (off_deg, p.last.mode)


def test_a_turn_the_vehicle_lags_behind_continues_from_the_measured_yaw(shared):
    # The same start; once the turn's plan faces 80°, the measured yaw is 60° (20° behind: beyond the 15°
    # stitching tolerance, as on loose ground in the closed loop). The goal is then 93.5° − 60° = 33.5° away,
    # within the 45° a turn starts for — dropping the turn there left the vehicle standing 17° short of the
    # goal (measured). It turns on from the measured yaw to face the goal (ruckig's plan ends within 1e-3 rad).
    p = PrimitivePlanner(shared[0], np.array([[0.0, 0.0], [80.0, 0.0]]), weights=PAPER_WEIGHTS["rough"],
                         clusters=shared[1])
    for k, x, y, yaw, v in _drive(p, *PAST_THE_LINE, 0.0, 100):
        if yaw >= np.deg2rad(80.0):
            break
    assert p.last.mode == "pivot"
    plan = p.plan(PlannerInputs(x, y, float(np.deg2rad(60.0)), 0.0), (k + 1) * 100_000_000)
    assert p.last.mode == "pivot" and plan.yaw_rad[0] == pytest.approx(np.deg2rad(60.0))  # from the measured yaw
    assert plan.yaw_rad[-1] == pytest.approx(np.arctan2(-y, 80.0 - x), abs=1e-3)  # facing the goal at its end


def test_standing_within_1_5_m_of_the_goal_past_the_line_it_does_not_turn(shared):
    # Arrived: 0.14 m past the line and 1.3 m beside the goal (< GOAL_REACHED_M = 1.5 m), facing 33° away from
    # it — no turn on the spot (a creep of ≥ 2.7 m facing the goal would end ≥ 1.4 m beyond it: no closer); it
    # stands (the drive's 2 m goal radius holds it reached).
    p = _planner(shared, np.array([[0.0, 0.0], [80.0, 0.0]]))
    plans = []
    for k, x, y, yaw, v in _drive(p, 80.14, -1.3, float(np.deg2rad(-33.0)), 0.0, 30):
        plans.append((k, p.last.mode, x, y, yaw, v))
    assert all(m.startswith("stop") for k, m, *_ in plans)  # from the first plan on (found at the goal at once)
    assert all(abs(v) < 1e-3 for *_, v in plans)  # standing throughout
    k, m, x, y, yaw, v = plans[-1]
    assert np.hypot(x - 80.14, y + 1.3) < 1e-3 and abs(yaw - np.deg2rad(-33.0)) < np.deg2rad(1.0)  # where it stood (±1 mm)


@pytest.mark.parametrize("start, why", [
    ((40.0, 0.0, np.deg2rad(30.0), 0.0), "30° off: within the 45° the forward arcs handle"),
    ((40.0, 0.0, np.deg2rad(90.0), 1.0), "1 m/s: not standing"),
    ((79.5, 0.0, np.deg2rad(90.0), 0.0), "0.5 m before the goal: less than the 1 m it turns for"),
])
def test_no_turn_on_the_spot_unless_standing_far_off_heading_with_route_left(shared, start, why):
    p = _planner(shared, np.array([[30.0, 0.0], [80.0, 0.0]]), stitch=False)
    for k in range(5):  # every plan from the same measured state (stitch=False), from the first one on
        p.plan(PlannerInputs(*start), k * 100_000_000)
        assert p.last.mode != "pivot", why


def test_no_turn_on_the_spot_into_a_roll_beyond_the_limit(shared):
    # Standing at (40, 0) facing +y (90° left of a route along +x). On flat ground it turns right onto the
    # route. On a 20° side slope of the route (z = tan 20° · y_world = 0.364 y; the layers are in the
    # vehicle's frame, facing up it: z = 0.364 x) it now stands level, but facing the route the half gauge
    # lies across the slope: 0.364 > tan 15° = 0.268 — the turn would roll it to 20°, so no turn (the
    # primitives drive on instead). Turning *out of* a roll is allowed: standing across the slope (facing
    # the route's direction +90° on a slope along world x, rolled 20° now), the turn to face the route lowers it.
    g = GridGeometry.from_config(GridConfig())
    xc, yc = g.centres_xy
    route = np.array([[20.0, 0.0], [80.0, 0.0]])
    standing = PlannerInputs(40.0, 0.0, np.pi / 2, 0.0)
    for layer, turns in ((np.zeros(g.shape), True), (np.tan(np.deg2rad(20.0)) * xc, False),
                         (np.tan(np.deg2rad(20.0)) * yc, True)):
        p = _planner(shared, route, stitch=False)
        stack = CostLayers(g, layer, np.zeros(g.shape))
        for k in range(3):  # every plan from the same measured state (stitch=False), from the first one on
            p.plan(standing.with_maps(stack), k * 100_000_000)
            assert (p.last.mode == "pivot") == turns, (turns, k, p.last.mode)


def test_no_turn_on_the_spot_into_a_roll_the_attitude_measures(shared):
    # M_h is blind under the vehicle (filled flat from coarser cells); the attitude is not. Standing at (40, 0)
    # facing +y, 90° left of a route along +x, on flat layers: level, it turns onto the route. Measured
    # pitched 20° nose up (θ = −20°: facing up a 20° slope rising along world y), facing the route would put
    # the slope across the tracks: |tan θ · sin(−90°)| = tan 20° = 0.364 > tan 15° = 0.268 — no turn.
    g = GridGeometry.from_config(GridConfig())
    route = np.array([[20.0, 0.0], [80.0, 0.0]])
    stack = CostLayers(g, np.zeros(g.shape), np.zeros(g.shape))
    for pitch_deg, turns in ((0.0, True), (-20.0, False), (-10.0, True)):  # 10°: tan 10° = 0.176 < 0.268
        p = _planner(shared, route, stitch=False)
        standing = PlannerInputs(40.0, 0.0, np.pi / 2, 0.0, roll_rad=0.0, pitch_rad=float(np.deg2rad(pitch_deg)))
        for k in range(3):
            p.plan(standing.with_maps(stack), k * 100_000_000)
            assert (p.last.mode == "pivot") == turns, (pitch_deg, k, p.last.mode)
