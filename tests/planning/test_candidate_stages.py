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
from tests.costs.conftest import grid, stack
from tests.planning.stage_contexts import all_alive, constant_speed, stage_context, straight_profile


def test_prefer_keeps_the_preferred_unless_none_is_left():
    alive = np.array([True, True, False])
    assert prefer(alive, np.array([False, True, True])).tolist() == [False, True, False]
    assert prefer(alive, np.array([False, False, True])).tolist() == [True, True, False]  # none left: unchanged


def test_drivable_keeps_the_start_speed_and_the_roll_limit():
    # starts at 4.0, 4.4, 5.0, 3.0 m/s against a 4.0 m/s start: within 0.5 m/s of the closest (gap 0) -> first two
    b = stack(constant_speed(4.0), constant_speed(4.4), constant_speed(5.0), constant_speed(3.0))
    assert drivable(all_alive(4), stage_context(b)).tolist() == [True, True, False, False]
    # a side slope of 0.5 m per m across y (26.6° > 15°) everywhere: no candidate passes, so none is ruled out
    g = grid()
    side = 0.5 * g.centres_xy[1]
    assert drivable(all_alive(4), stage_context(b, elevation=side)).tolist() == [True, True, False, False]
    # the slope only where y > 1 m: the candidate at y = 3 rolls, the one at y = 0 (half gauge 1 m) does not
    b2 = stack(constant_speed(4.0), constant_speed(4.0, y_m=3.0))
    ramp = np.where(g.centres_xy[1] > 1.0, 0.5 * (g.centres_xy[1] - 1.0), 0.0)
    assert drivable(all_alive(2), stage_context(b2, elevation=ramp)).tolist() == [True, False]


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
