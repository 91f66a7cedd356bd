"""The hard filters of selection = "costs" (planning/hard_filters.py) on hand-built candidates: each keeps
what may be driven and prefers — where nothing passes, it keeps what is left."""

from __future__ import annotations

import numpy as np

from planning.hard_filters import clear_of, on_map, run_hard_filters, short_of_goal
from tests.costs.conftest import stack
from tests.planning.stage_contexts import all_alive, constant_speed, stage_context


def test_a_candidate_leaving_the_map_is_out():
    # the grid spans x −10 … 54 m: 6 s at 4 m/s ends at 24 m (on it), at 10 m/s at 60 m (off it)
    ctx = stage_context(stack(constant_speed(4.0), constant_speed(10.0)))
    assert on_map(all_alive(2), ctx).tolist() == [True, False]
    assert on_map(np.array([False, True]), ctx).tolist() == [False, True]  # nothing else left: kept


def test_a_candidate_over_an_obstacle_cell_is_out():
    # an obstacle cell at x = 20 m on the route: 4 m/s reaches 24 m through it, 2 m/s ends at 12 m before it
    batch = stack(constant_speed(4.0), constant_speed(2.0))
    ctx = stage_context(batch)
    g = ctx.candidates.geometry
    obstacle = np.zeros(g.shape)
    x, y = g.centres_xy
    obstacle[(np.abs(x - 20.0) < 0.6) & (np.abs(y) < 0.6)] = 1.0
    assert clear_of(obstacle)(all_alive(2), ctx).tolist() == [False, True]
    assert clear_of(None)(all_alive(2), ctx).tolist() == [True, True]  # layers without M_o: all kept
    assert clear_of(np.zeros(g.shape))(all_alive(2), ctx).tolist() == [True, True]


def test_past_the_goal_is_out_only_with_the_goal_in_reach():
    # goal at x = 15 m: 2 m/s ends at 12 m (short), 4 m/s at 24 m (9 m past the line, > 0.5 m)
    batch = stack(constant_speed(2.0), constant_speed(4.0))
    assert short_of_goal(all_alive(2), stage_context(batch, in_reach=True, goal_x=15.0)).tolist() == [True, False]
    assert short_of_goal(all_alive(2), stage_context(batch, in_reach=False, goal_x=15.0)).tolist() == [True, True]


def test_progress_and_the_corridor_are_no_filters():
    # 6 m left of the route and at a quarter of the reference distance: the stages drop both; the hard
    # filters keep them for the costs (J_Γ in time) to weigh
    batch = stack(constant_speed(4.0), constant_speed(1.0), constant_speed(4.0, y_m=6.0))
    drivable, selectable = run_hard_filters(all_alive(3), stage_context(batch, start_speed=4.0, reference=24.0))
    # start speeds 4, 1, 4 against 4: within 0.5 m/s of the closest (gap 0) only rows 0 and 2 are drivable
    assert drivable.tolist() == [True, False, True] and selectable.tolist() == [True, False, True]
