"""Each selection stage of the primitive planner on its own, on hand-built candidates whose lengths, speeds
and end points can be worked out on paper (planning/candidate_stages.py)."""

from __future__ import annotations

import numpy as np

from planning.candidate_stages import (
    CONTINUITY_COST_PER_MPS,
    STAGES,
    corridor,
    drivable,
    goal,
    keep_moving,
    least_cost,
    prefer,
    progress,
    run_stages,
    stop,
)
from tests.costs.conftest import Batch, grid, stack
from tests.planning.stage_contexts import all_alive, constant_speed, stage_context, straight_profile


def test_prefer_keeps_the_preferred_unless_none_is_left():
    alive = np.array([True, True, False])
    assert prefer(alive, np.array([False, True, True])).tolist() == [False, True, False]
    assert prefer(alive, np.array([False, False, True])).tolist() == [True, True, False]  # none left: unchanged


def test_drivable_keeps_the_start_speed_and_the_roll_limit():
    # starts at 4.0, 4.4, 5.0, 3.0 m/s against a 4.0 m/s start: within 0.5 m/s of the closest (gap 0) -> first two
    b = stack(constant_speed(4.0), constant_speed(4.4), constant_speed(5.0), constant_speed(3.0))
    assert drivable(all_alive(4), stage_context(b)).tolist() == [True, True, False, False]
    # a side slope of 0.5 m per m across y (26.6° > 15°) everywhere: none passes, all roll alike, none is ruled out
    g = grid()
    side = 0.5 * g.centres_xy[1]
    assert drivable(all_alive(4), stage_context(b, elevation=side)).tolist() == [True, True, False, False]
    # the slope only where y > 1 m: the candidate at y = 3 rolls, the one at y = 0 (half gauge 1 m) does not
    b2 = stack(constant_speed(4.0), constant_speed(4.0, y_m=3.0))
    ramp = np.where(g.centres_xy[1] > 1.0, 0.5 * (g.centres_xy[1] - 1.0), 0.0)
    assert drivable(all_alive(2), stage_context(b2, elevation=ramp)).tolist() == [True, False]
    # Beyond the limit everywhere, the roll limit does not give up: the least-rolling are kept. h = 0.35·y +
    # 0.3·max(y − 2, 0): at y = 0 the half-gauge slopes are 0.35 (19.3° > 15°), at y = 3 (tracks at 2 and 4 m)
    # 0.65 (33°) — only the first is kept (a preferring stage kept both).
    steeper = 0.35 * g.centres_xy[1] + 0.3 * np.maximum(g.centres_xy[1] - 2.0, 0.0)
    assert drivable(all_alive(2), stage_context(b2, elevation=steeper)).tolist() == [True, False]



def test_drivable_reads_the_roll_near_the_vehicle_from_its_attitude():
    # Flat layers (M_h is blind under the vehicle), but the vehicle measures 20° of roll: the ground plane under
    # it. Facing on (θ = 0) the near points roll tan 20° = 0.364 > tan 15° = 0.268; a candidate facing 90° off
    # the measured heading has the level axis across its tracks: |tan 0 · sin 90° + tan 20° · cos 90°| = 0.
    across = constant_speed(4.0)
    turned = Batch(across.x_m, across.y_m, np.full_like(across.x_m, np.pi / 2), across.speed_mps,
                   across.curvature_per_m)
    b = stack(across, turned)
    rolled = stage_context(b, roll_rad=float(np.deg2rad(20.0)))
    assert drivable(all_alive(2), rolled).tolist() == [False, True]
    assert np.allclose(rolled.cross_slopes.max(axis=1), [np.tan(np.deg2rad(20.0)), 0.0], atol=1e-12)
    # 10° of roll: tan 10° = 0.176 ≤ 0.268, both within the limit
    assert drivable(all_alive(2), stage_context(b, roll_rad=float(np.deg2rad(10.0)))).tolist() == [True, True]
    # The attitude measured facing 90° left of the start frame's x axis (a stitched start): now the candidate
    # facing π/2 faces as measured (Δ = 0: tan 20°, out) and the one facing 0 is 90° off it (Δ = −90°: 0, in).
    turned_frame = stage_context(b, roll_rad=float(np.deg2rad(20.0)), measured_heading_rad=np.pi / 2)
    assert np.allclose(turned_frame.cross_slopes.max(axis=1), [0.0, np.tan(np.deg2rad(20.0))], atol=1e-12)
    assert drivable(all_alive(2), turned_frame).tolist() == [True, False]



def test_beyond_the_roll_limit_it_turns_out_of_the_roll_rather_than_creep_on():
    # Rolled 20° now, crawling at 0.5 m/s (3 m in 6 s: every point within the 5 m near field). Creeping on
    # straight keeps tan 20° = 0.364 at every point; turning to 90° off by the end starts there too (the same
    # largest roll: a tie) but rolls less on average (cos of the heading: mean of tan 20° · cos θ over the
    # points < 0.364). The creep would ratchet the vehicle deeper, plan after plan; the turn is kept alone.
    creep = constant_speed(0.5)
    turn = Batch(creep.x_m, creep.y_m, np.linspace(0.0, np.pi / 2, creep.x_m.shape[1])[None], creep.speed_mps,
                 creep.curvature_per_m)
    ctx = stage_context(stack(creep, turn), start_speed=0.5, roll_rad=float(np.deg2rad(20.0)))
    largest = ctx.cross_slopes.max(axis=1)
    assert np.allclose(largest, np.tan(np.deg2rad(20.0)))  # both beyond 0.268, tied on the largest
    assert ctx.cross_slopes[1].mean() < ctx.cross_slopes[0].mean() - 0.1
    assert drivable(all_alive(2), ctx).tolist() == [False, True]


def test_rolled_beyond_the_limit_at_speed_it_brakes():
    # Rolled 20° now at 4 m/s, flat layers beyond the 5 m near field. Driving on at 4 m/s leaves the near field
    # after 1.25 s and then reads 0 on the map, so on average it rolls less than braking to a stop within it
    # (4 m over 2 s: every point near, tan 20° each) — yet both reach tan 20° = 0.364 > 0.268 at the start, and
    # a vehicle beyond the limit now ends standing: the braking one is kept.
    onward, braking = constant_speed(4.0), straight_profile(np.r_[np.linspace(4.0, 0.0, 21), np.zeros(40)])
    ctx = stage_context(stack(onward, braking), roll_rad=float(np.deg2rad(20.0)))
    assert ctx.cross_slopes[0].mean() < ctx.cross_slopes[1].mean()  # the mean alone would drive on
    assert drivable(all_alive(2), ctx).tolist() == [False, True]
    # not beyond the limit now (10°): both within it, both kept
    assert drivable(all_alive(2), stage_context(stack(onward, braking), roll_rad=float(np.deg2rad(10.0)))).tolist() \
        == [True, True]


def test_stop_keeps_plans_that_end_standing_no_faster_than_now():
    standing = straight_profile(np.linspace(4.0, 0.0, 61))  # brakes from 4 m/s to 0
    speeding = straight_profile(np.concatenate([np.linspace(4.0, 5.0, 30), np.linspace(5.0, 0.0, 31)]))  # 5 > 4 + 0.1
    rolling = constant_speed(4.0)  # never stands
    b = stack(standing, speeding, rolling)
    assert stop(all_alive(3), stage_context(b, stopping=True)).tolist() == [True, False, False]
    # moving: not this stage's
    assert stop(all_alive(3), stage_context(b, stopping=False)).tolist() == [True, True, True]
    # from a standstill short of the goal it may creep: up to 1.0 + 0.1 m/s, not 2 m/s
    creep = straight_profile(np.concatenate([np.linspace(0.0, 1.0, 30), np.linspace(1.0, 0.0, 31)]))
    faster = straight_profile(np.concatenate([np.linspace(0.0, 2.0, 30), np.linspace(2.0, 0.0, 31)]))
    ctx = stage_context(stack(creep, faster), start_speed=0.0, stopping=True)
    assert stop(all_alive(2), ctx).tolist() == [True, False]


def test_keep_moving_drops_candidates_covering_under_half_the_reference_near_the_goal():
    b = stack(constant_speed(4.0), constant_speed(1.0))  # 24 m and 6 m over 6 s
    ctx = stage_context(b, reference=24.0, in_reach=True)
    assert keep_moving(all_alive(2), ctx).tolist() == [True, False]  # 6 m < 0.5 × 24 m
    assert keep_moving(all_alive(2), stage_context(b, reference=24.0, in_reach=False)).tolist() == [True, True]
    ctx = stage_context(b, reference=24.0, in_reach=True, stopping=True)
    assert keep_moving(all_alive(2), ctx).tolist() == [True, True]


def test_goal_narrows_the_corridor_and_holds_the_finish_line():
    # end offsets 0.5, 1.8 and 0.2 m off the route; the goal corridor is 1 m: the second is out
    b = stack(constant_speed(4.0, y_m=0.5), constant_speed(4.0, y_m=1.8), constant_speed(2.0, y_m=0.2))
    ctx = stage_context(b, in_reach=True, goal_x=20.0)
    # the finish line at x = 20: the 4 m/s ones run to 24 m (4 m past, > 0.5 m), the 2 m/s one to 12 m
    assert goal(all_alive(3), ctx).tolist() == [False, False, True]
    assert goal(all_alive(3), stage_context(b, in_reach=False, goal_x=20.0)).tolist() == [True, True, True]
    # every candidate past the line: those that cross it least (within 0.5 m of the least) stay
    b2 = stack(constant_speed(4.0, y_m=0.1), constant_speed(3.0, y_m=0.1))  # 24 m and 18 m
    assert goal(all_alive(2), stage_context(b2, in_reach=True, goal_x=10.0)).tolist() == [False, True]


def test_progress_matches_the_reference_distance_or_the_stop_nearest_the_goal():
    b = stack(constant_speed(4.0), constant_speed(3.5), constant_speed(3.0))  # 24, 21 and 18 m
    # within 15 % of 24 m (3.6 m) of the closest (gap 0): 24 and 21 m
    assert progress(all_alive(3), stage_context(b, reference=24.0)).tolist() == [True, True, False]
    # stopping, the goal at x = 20 m: they end 4, 1 and 2 m from it; within 0.5 m of the least (1 m): the second
    ctx = stage_context(b, reference=24.0, stopping=True, goal_x=20.0)
    assert progress(all_alive(3), ctx).tolist() == [False, True, False]


def test_corridor_keeps_end_points_near_the_route_or_the_closest():
    b = stack(constant_speed(4.0, y_m=1.0), constant_speed(4.0, y_m=5.0), constant_speed(4.0, y_m=3.5))
    assert corridor(all_alive(3), stage_context(b, corridor_m=3.0)).tolist() == [True, False, False]
    ctx = stage_context(b, corridor_m=3.0, in_reach=True)
    assert corridor(all_alive(3), ctx).tolist() == [True, True, True]  # goal's job
    # all farther than 3 m: within 1 m of the closest (3.5 m) -> 3.5 and not 5.0
    far = stack(constant_speed(4.0, y_m=5.0), constant_speed(4.0, y_m=3.5))
    assert corridor(all_alive(2), stage_context(far, corridor_m=3.0)).tolist() == [False, True]


def test_the_stages_run_in_their_order_and_report_the_drivable_set():
    assert [name for name, _ in STAGES] == ["drivable", "stop", "keep_moving", "goal", "progress", "corridor"]
    b = stack(constant_speed(4.0), constant_speed(3.0), constant_speed(4.2, y_m=5.0), constant_speed(6.0))
    drivable_rows, alive = run_stages(all_alive(4), stage_context(b, reference=24.0))
    assert drivable_rows.tolist() == [True, False, True, False]  # 3.0 and 6.0 m/s start off the 4 m/s start
    assert alive.tolist() == [True, False, False, False]  # the one 5 m off the route is out of the corridor


def test_least_cost_adds_the_continuity_cost_and_chooses_among_the_alive():
    b = stack(constant_speed(4.0), constant_speed(4.4), constant_speed(4.0))
    ctx = stage_context(b)
    costs = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.5, 0.0]])
    weights = np.array([1.0, 1.0, 1.0, 1.0])
    choice = least_cost(np.array([True, True, True]), ctx, lambda rows: costs[rows], weights, np.arange(3))
    # f = w·J / Σw + 0.5 per m/s of start step: 0.25, 0 + 0.5 × 0.4 = 0.2, 0.125 -> row 2
    np.testing.assert_allclose(choice.total, [0.25, CONTINUITY_COST_PER_MPS * 0.4, 0.125])
    assert choice.chosen == 2
    choice = least_cost(np.array([True, True, False]), ctx, lambda rows: costs[rows], weights, np.arange(3))
    assert choice.chosen == 1 and np.isinf(choice.total[2])  # row 2 not selectable
    only = least_cost(np.array([False, True, False]), ctx, lambda rows: costs[rows], weights, np.array([1]))
    assert only.chosen == 1 and np.isnan(only.costs[0]).all()  # row 0 never costed
