import math

import numpy as np
import pytest

from sim_bridge.route_follower import FollowerConfig, Pose2D, RouteFollower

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


def test_engaged_mid_route_it_finds_its_place_on_the_first_step():
    # A 100 m route of 1 m segments, the vehicle engaged 60 m along it: the first projection searches the whole
    # route (a window of 15 m from s = 0 found s = 16 — the window's last segment's end — and aimed there),
    # the later ones the window ahead of the progress.
    route = np.stack([np.linspace(0.0, 100.0, 101), np.zeros(101)], axis=1)
    f = RouteFollower(route, track_gauge_m=2.0)
    cmd = f.step(Pose2D(60.0, 0.5, 0.0, 0.0), 0)
    assert f.progress_m == pytest.approx(60.0) and cmd.cross_track_m == pytest.approx(0.5)
    f.step(Pose2D(61.0, 0.0, 0.0, 1.0), 1)
    assert f.progress_m == pytest.approx(61.0)


def test_on_a_loop_it_starts_at_the_start_not_at_the_goal_beside_it():
    # A 40 m square loop ending where it starts: at the start both s = 0 and s = 40 are 0 m away. The earliest
    # place as near as the nearest (within 2 m) is s = 0 — the nearest alone could be the goal, reached at once.
    loop = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0], [0.0, 0.5]])
    f = RouteFollower(loop, track_gauge_m=2.0)
    cmd = f.step(Pose2D(0.2, 0.0, 0.0, 0.0), 0)  # 0.2 m from s = 0.2, 0.54 m from the end (0, 0.5)
    assert f.progress_m == pytest.approx(0.2) and not cmd.goal_reached
