import math

import numpy as np
import pytest

from planning.route_follower import FollowerConfig, Pose2D, RouteFollower

ROUTE = np.array([[0.0, 0.0], [100.0, 0.0]])


def test_on_route_drives_straight_at_cruise_speed():
    f = RouteFollower(ROUTE, track_gauge_m=2.0, config=FollowerConfig(cruise_speed_mps=5.0))
    cmd = f.step(Pose2D(10.0, 0.0, 0.0, 5.0), 0)
    assert cmd.left_mps == pytest.approx(5.0) and cmd.right_mps == pytest.approx(5.0)
    assert cmd.cross_track_m == pytest.approx(0.0)


def test_left_of_route_steers_right_with_pure_pursuit_curvature():
    f = RouteFollower(ROUTE, track_gauge_m=2.0)
    cmd = f.step(Pose2D(10.0, 1.0, 0.0, 0.0), 0)
    # look-ahead 5 m along the route from the projection (10, 0): target (15, 0);
    # α = atan2(-1, 5), L = √26: κ = 2 sin α / L = 2·(−1/√26)/√26 = −2/26
    assert cmd.curvature_per_m == pytest.approx(-2 / 26)
    assert cmd.cross_track_m == pytest.approx(1.0)
    assert cmd.left_mps > cmd.right_mps
    v = cmd.speed_mps
    assert cmd.left_mps - cmd.right_mps == pytest.approx(v * (2 / 26) * 2.0)  # ω·B


def test_stops_at_the_goal_and_slows_before_it():
    f = RouteFollower(ROUTE, track_gauge_m=2.0, config=FollowerConfig(brake_decel_mps2=0.8, goal_tolerance_m=2.0))
    near = f.step(Pose2D(95.0, 0.0, 0.0, 3.0), 0)
    assert near.speed_mps == pytest.approx(math.sqrt(2 * 0.8 * 3.0) + 0.3)  # 5 m left, 2 m tolerance
    done = f.step(Pose2D(98.5, 0.0, 0.0, 1.0), 1)
    assert done.goal_reached and done.left_mps == 0.0 and done.right_mps == 0.0


def test_rejects_bad_routes():
    with pytest.raises(ValueError, match="repeated"):
        RouteFollower(np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]), 2.0)
    with pytest.raises(ValueError, match="finite"):
        RouteFollower(np.array([[0.0, np.nan], [1.0, 0.0]]), 2.0)
