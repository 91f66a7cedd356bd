"""The first place on a route: the earliest as near as the nearest."""

import numpy as np
import pytest

from planning.route.localisation import earliest_nearest
from planning.route.reference_planner import RouteTrajectoryPlanner


def test_the_nearest_point_of_the_earliest_pass_as_near_as_the_nearest():
    # nearest 0.3 m (index 6); within 0.3 + 2.0 = 2.3 m: indices 1–2 (a first pass, nearest 1.2 m at 2) and 5–7
    assert earliest_nearest(np.array([2.4, 2.2, 1.2, 5.0, 9.0, 1.0, 0.3, 1.0])) == 2
    # with 0.5 m only the second pass is as near: its nearest, index 6
    assert earliest_nearest(np.array([2.4, 2.2, 1.2, 5.0, 9.0, 1.0, 0.3, 1.0]), tolerance_m=0.5) == 6
    # a single pass running to the route's end: its nearest point
    assert earliest_nearest(np.array([9.0, 3.0, 1.0, 0.5])) == 3


def test_bad_distances_are_refused_with_what_was_wrong():
    with pytest.raises(ValueError, match="non-empty finite"):
        earliest_nearest(np.array([1.0, np.nan]))
    with pytest.raises(ValueError, match="non-empty finite"):
        earliest_nearest(np.array([]))


def test_the_route_planner_finds_a_vehicle_mid_route_on_its_first_call_then_searches_ahead():
    # A 300 m straight route (resampled every 0.5 m): 240 m along it on the first call (the window alone, 20 m
    # per call from s = 0, gave 20 m), then a point 10 m on: 250 m.
    p = RouteTrajectoryPlanner(np.array([[0.0, 0.0], [300.0, 0.0]]))
    assert p.progress_m(240.0, 0.5) == pytest.approx(240.0)
    assert p.progress_m(250.0, 0.0) == pytest.approx(250.0)


def test_a_non_finite_first_pose_is_refused_and_the_next_good_one_still_searches_the_whole_route():
    p = RouteTrajectoryPlanner(np.array([[0.0, 0.0], [300.0, 0.0]]))
    with pytest.raises(ValueError, match="finite"):
        p.progress_m(float("nan"), 0.0)
    assert p.progress_m(240.0, 0.0) == pytest.approx(240.0)
