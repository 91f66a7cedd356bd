"""The pybullet tracked vehicle: skid-steer calibration and attitude on slopes (measured, not assumed)."""

import numpy as np
import pytest

from sim_bridge.sim_config import SimConfig
from sim_bridge.world.physics_world import PhysicsWorld
from tests.conftest import plane_scenario

GAUGE_M = SimConfig().vehicle.geometry.track_gauge_m  # B = 2.0 m


def _mean_yaw_rate(world, left, right, settle_steps=1000, measure_steps=400):
    """Steady-state yaw rate: 5 s to ramp up and break lateral static friction away, then 2 s measured."""
    for _ in range(settle_steps):
        world.step(left, right)
    rates = []
    for _ in range(measure_steps):
        world.step(left, right)
        rates.append(world.vehicle.truth().angular_velocity_radps[2])
    return float(np.mean(rates))


@pytest.mark.parametrize("left,right", [(2.0, 3.0), (1.0, 3.0), (-1.0, 1.0), (3.0, 5.0), (4.0, 2.0)])
def test_flat_ground_yaw_rate_within_20_percent_of_kinematic(left, right):
    with PhysicsWorld(plane_scenario(), SimConfig()) as world:
        measured = _mean_yaw_rate(world, left, right)
    kinematic = (right - left) / GAUGE_M  # e.g. (3 − 1) / 2.0 = 1.0 rad/s
    assert measured == pytest.approx(kinematic, rel=0.2)


def test_straight_drive_reaches_commanded_speed():
    with PhysicsWorld(plane_scenario(), SimConfig()) as world:
        for _ in range(800):  # 4 s: 2 s of 1.5 m/s² ramp to 3 m/s, then steady
            world.step(3.0, 3.0)
        t = world.vehicle.truth()
    assert np.hypot(*t.velocity_mps[:2]) == pytest.approx(3.0, abs=0.15)
    assert t.track_speed_left_mps == pytest.approx(3.0, abs=0.05)
    assert abs(t.angular_velocity_radps[2]) < 0.02


@pytest.mark.parametrize("slope_deg", [10.0, 20.0])
def test_roll_follows_a_cross_slope_and_the_vehicle_holds_on_it(slope_deg):
    with PhysicsWorld(plane_scenario(cross_slope_deg=slope_deg), SimConfig()) as world:
        p0 = world.vehicle.truth().position_m
        for _ in range(600):  # 3 s standing
            world.step(0.0, 0.0)
        t = world.vehicle.truth()
    # REP-103: ground rising to the left (+y) rolls the vehicle positive
    assert np.rad2deg(t.rpy_rad[0]) == pytest.approx(slope_deg, abs=1.5)
    assert abs(np.rad2deg(t.rpy_rad[1])) < 1.0
    assert np.hypot(*(t.position_m[:2] - p0[:2])) < 0.2  # side-slip resisted: < 0.2 m in 3 s


def test_pitch_follows_a_climb():
    s = plane_scenario(cross_slope_deg=15.0, yaw_rad=np.pi / 2)  # facing +y: straight up the 15° slope
    with PhysicsWorld(s, SimConfig()) as world:
        for _ in range(400):
            world.step(1.0, 1.0)
        t = world.vehicle.truth()
    assert np.rad2deg(t.rpy_rad[1]) == pytest.approx(-15.0, abs=1.5)  # nose up = negative pitch
    assert t.velocity_mps[2] > 0.1  # climbing
