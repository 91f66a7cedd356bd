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
