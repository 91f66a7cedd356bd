"""A weight frame from a real plan: the primitive planner's candidates against a prediction, in the
prediction's time and frame; arc-length alignment ignores a speed the weights cannot change."""

from __future__ import annotations

import numpy as np
import pytest

from planning.paper_weights import PAPER_WEIGHTS
from planning.planner import PlannerInputs
from planning.primitive_planner import PrimitivePlanner
from planning.primitives.library import PrimitiveLibrary, default_library_path
from planning.weights.plan_frames import plan_frame
from planning.weights.predicted_trajectory import PredictedTrajectory

ROUTE = np.array([[0.0, 0.0], [300.0, 0.0]])
NOW_NS = 5_000_000_000


@pytest.fixture(scope="module")
def record():
    """One plan at 3 m/s heading along a straight, flat route from (10, 0)."""
    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    planner = PrimitivePlanner(lib, ROUTE, weights=PAPER_WEIGHTS["base"])
    assert planner.plan(PlannerInputs(10.0, 0.0, 0.0, 3.0), NOW_NS) is not None
    return planner.last


def _straight(speed_mps, y_m=0.0, stamp_ns=NOW_NS, yaw=0.0, x0=10.0):
    """A prediction from the ego at (x0, y_m) with heading yaw: straight ahead at a constant speed."""
    t = np.arange(1, 61) * 0.1
    return PredictedTrajectory.from_ego_frame(stamp_ns, np.column_stack([speed_mps * t, 0 * t]), (x0, y_m, yaw))


def test_the_prediction_moves_from_its_ego_frame_into_the_world_and_any_pose_frame():
    # ego at (2, 3) heading +90°: 1 m ahead in its frame is (2, 4) in the world …
    p = PredictedTrajectory.from_ego_frame(0, np.array([[1.0, 0.0], [2.0, 0.0]]), (2.0, 3.0, np.pi / 2))
    np.testing.assert_allclose(p.xy_m, [[2, 3], [2, 4], [2, 5]], atol=1e-12)
    # … and 0.15 s later (halfway between 0.1 and 0.2 s: 1.5 m ahead), seen from (2, 3) heading +90°: (1.5, 0)
    np.testing.assert_allclose(p.at(50_000_000, [0.1], (2.0, 3.0, np.pi / 2)), [[1.5, 0.0]], atol=1e-12)
    with pytest.raises(ValueError, match="finite"):
        PredictedTrajectory.from_ego_frame(0, np.array([[np.nan, 0.0]]), (0.0, 0.0, 0.0))


def test_the_straight_candidate_is_nearest_a_straight_prediction(record):
    # a straight path longer than any candidate (6 m/s over 6 s = 36 m): compared along it
    frame = plan_frame(record, _straight(6.0))
    assert len(frame) == np.count_nonzero(np.isfinite(record.total))  # the selectable candidates, all of them
    # the candidate the base weights chose on flat ground runs straight along the route: on the path
    rows = np.flatnonzero(np.isfinite(record.total))
    chosen = int(np.flatnonzero(rows == record.chosen)[0])
    assert frame.distances_m[chosen] < 0.05 and frame.distances_m[chosen] <= frame.distances_m.min() + 0.01
    # a prediction 2 m to the left: the nearest candidate is one ending left of the straight one
    left = plan_frame(record, _straight(6.0, y_m=2.0))
    ends_y = record.prepared.coordinates[1][record.prepared.rows[rows], -1]
    assert ends_y[np.argmin(left.distances_m)] > ends_y[chosen] + 0.5


def test_arc_length_alignment_ignores_speed_time_alignment_does_not(record):
    # the same straight path at 6 or 8 m/s (both longer than every candidate): the same distances
    fast, faster = plan_frame(record, _straight(6.0)), plan_frame(record, _straight(8.0))
    np.testing.assert_allclose(faster.distances_m, fast.distances_m, atol=1e-9)
    # compared in time, every candidate (3 → at most 5 m/s) lags the 8 m/s prediction: point h at least
    # (8 − 5) · 0.1 h m behind late in the horizon, a mean over 6 s of several metres
    timed = plan_frame(record, _straight(8.0), alignment="time")
    assert timed.distances_m.min() > 5.0 and fast.distances_m.min() < 0.05
    # a prediction shorter than the candidates (3 m/s: 18 m): points past its end compare with its end
    short = plan_frame(record, _straight(3.0))
    assert short.distances_m[np.argmin(fast.distances_m)] > 0.3


def test_a_bad_request_is_named(record):
    with pytest.raises(ValueError, match="candidate_set must be"):
        plan_frame(record, _straight(3.0), candidate_set="every")
    with pytest.raises(ValueError, match="alignment must be"):
        plan_frame(record, _straight(3.0), alignment="space")
    costed = plan_frame(record, _straight(3.0), candidate_set="costed")
    assert len(costed) >= len(plan_frame(record, _straight(3.0)))


def test_the_drivable_frame_holds_the_selectable_candidates_and_a_spread_of_the_other_drivable_ones():
    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    plain = PrimitivePlanner(lib, ROUTE, weights=PAPER_WEIGHTS["base"])
    sampled = PrimitivePlanner(lib, ROUTE, weights=PAPER_WEIGHTS["base"], clusters=plain.clusters)
    sampled.learner_sample = 40
    inputs = PlannerInputs(10.0, 0.0, 0.0, 3.0)
    a, b = plain.plan(inputs, NOW_NS), sampled.plan(inputs, NOW_NS)
    # the extra costs never change the choice: the plan is the same candidate, the same points
    assert plain.last.chosen == sampled.last.chosen
    np.testing.assert_array_equal(a.x_m, b.x_m)
    rec = sampled.last
    selectable = np.flatnonzero(np.isfinite(rec.total))
    extra_drivable = np.count_nonzero(rec.drivable) - len(selectable)
    assert extra_drivable > 40  # on a straight at 3 m/s most of the bin is drivable, few end on the corridor
    assert rec.costed == len(selectable) + 40  # the selectable ones + 40 of the rest, costed
    frame = plan_frame(rec, _straight(3.0), candidate_set="drivable")
    assert len(frame) == len(selectable) + 40
    only = plan_frame(rec, _straight(3.0), candidate_set="selectable")
    # the selectable candidates are among them, with the same costs and distances
    rows = np.flatnonzero(np.all(np.isfinite(rec.costs), axis=1) & (rec.drivable | np.isfinite(rec.total)))
    inside = np.isin(rows, selectable)
    np.testing.assert_allclose(frame.costs[inside], only.costs)
    np.testing.assert_allclose(frame.distances_m[inside], only.distances_m)
    # a record without the drivable mask (another planner) falls back to the selectable candidates
    from dataclasses import replace

    assert len(plan_frame(replace(rec, drivable=None), _straight(3.0), candidate_set="drivable")) == len(selectable)


def test_spread_sample_keeps_the_ends_and_spaces_the_rest_evenly():
    from planning.primitive_planner import spread_sample

    rows = np.arange(100, 111)  # 11 rows
    np.testing.assert_array_equal(spread_sample(rows, 3), [100, 105, 110])  # linspace(0, 10, 3) = 0, 5, 10
    np.testing.assert_array_equal(spread_sample(rows, 20), rows)  # fewer than asked: all
    assert len(spread_sample(rows, 0)) == 0


def test_the_prediction_stands_where_it_crosses_the_goals_finish_line():
    # 4 m/s along +x from (10, 0) for 6 s (to x = 34); the goal at (20, 0.5), the finish line x = 20 across +x
    p = _straight(4.0)
    stopped = p.standing_at_goal(np.array([20.0, 0.5]), np.array([1.0, 0.0]))
    # it reaches x = 20 after 10 m = 2.5 s (point 25): up to there unchanged, from there on standing at (20, 0)
    np.testing.assert_array_equal(stopped.xy_m[:26], p.xy_m[:26])
    np.testing.assert_allclose(stopped.xy_m[25:], np.tile([20.0, 0.0], (36, 1)), atol=1e-12)
    np.testing.assert_array_equal(stopped.t_s, p.t_s)
    # between points: the crossing itself; 4 m/s over 0.1 s is 0.4 m, so a line at x = 20.2 falls mid-step
    mid = p.standing_at_goal(np.array([20.2, 0.0]), np.array([2.0, 0.0]))  # the direction need not be unit
    np.testing.assert_allclose(mid.xy_m[26:], np.tile([20.2, 0.0], (35, 1)), atol=1e-12)
    np.testing.assert_allclose(mid.xy_m[26 - 1], [20.0, 0.0], atol=1e-12)


def test_a_prediction_that_never_reaches_the_goal_or_starts_past_it_or_crosses_far_away_is_unchanged():
    p = _straight(4.0)  # x from 10 to 34
    assert p.standing_at_goal(np.array([50.0, 0.0]), np.array([1.0, 0.0])) is p  # short of the goal
    assert p.standing_at_goal(np.array([5.0, 0.0]), np.array([1.0, 0.0])) is p  # the ego is past it already
    # the line x = 20 is crossed at (20, 0), 15 m from a goal at (20, 15): another part of the route (> 10 m)
    assert p.standing_at_goal(np.array([20.0, 15.0]), np.array([1.0, 0.0])) is p


def test_the_learner_weighs_the_candidates_against_the_prediction_standing_at_the_goal():
    from vehicle.runtime.build import human_like_planner
    from vehicle.runtime.runtime_config import PlannerConfig, RouteConfig, RuntimeConfig

    lib = PrimitiveLibrary.load(default_library_path("tracked"), vehicle="tracked")
    inner = PrimitivePlanner(lib, np.array([[0.0, 0.0], [22.0, 0.0]]), weights=PAPER_WEIGHTS["base"])
    config = RuntimeConfig(route=RouteConfig(file="route.gpx"), planner=PlannerConfig(weight_mode="adaptive"))
    planner = human_like_planner(config, inner)  # the shipped ONNX export; no maps, so it predicts nothing
    try:
        planner.prediction = _straight(4.0)  # from (10, 0) on past the goal at x = 22 (it reaches x = 34)
        assert planner.plan(PlannerInputs(10.0, 0.0, 0.0, 3.0), NOW_NS) is not None
        stopped = _straight(4.0).standing_at_goal(np.array([22.0, 0.0]), np.array([1.0, 0.0]))
        assert stopped.xy_m[-1, 0] == 22.0  # the person stands at the goal from 3 s on
        expected = plan_frame(inner.last, stopped)
        np.testing.assert_array_equal(planner.last_frame.distances_m, expected.distances_m)
        past = plan_frame(inner.last, _straight(4.0))  # the raw prediction would have given other distances
        assert not np.allclose(past.distances_m, expected.distances_m)
    finally:
        planner.close()
