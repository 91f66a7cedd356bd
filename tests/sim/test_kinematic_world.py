"""The simulator's light vehicle model (sim_bridge/world/kinematic_world.py): skid-steer kinematics on the height
map, measured by the same sensors and ECU as the pybullet vehicle — for the guest where pybullet is too slow."""

import math

import numpy as np
import pytest

from can_dbc.database import load_database
from can_dbc.values import DriveMode
from sim_bridge.sim_config import SimConfig, TerrainConfig
from sim_bridge.simulated_vehicle import SimulatedVehicle
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.world.kinematic_world import quaternion_from_rpy, rotation_from_quaternion

TICK_NS = 10_000_000


def _drive(scenario: str, targets, seconds: float) -> SimulatedVehicle:
    sc = make_scenario(scenario, extent_m=100.0)
    v = SimulatedVehicle(sc, SimConfig(terrain=TerrainConfig(extent_m=100.0)), load_database(), mode=DriveMode.MANNED,
                         world="kinematic")
    v.driver_targets = targets
    for k in range(int(seconds * 100)):
        v.step(k * TICK_NS)
    return v


def test_tracks_follow_their_lag_and_turn_at_their_difference_over_the_gauge():
    v = _drive("base", (2.0, 2.0), 5.0)
    t = v.truth()
    start = v.scenario.start
    # a first-order lag of 0.15 s from rest: 2 m/s × (5 − 0.15 (1 − e^(−5/0.15))) = 9.70 m
    assert math.hypot(t.position_m[0] - start.x_m, t.position_m[1] - start.y_m) == pytest.approx(9.70, abs=0.01)
    assert t.track_speed_left_mps == pytest.approx(2.0, abs=1e-6)
    turning = _drive("base", (1.0, 2.0), 3.0).truth()
    assert turning.angular_velocity_radps[2] == pytest.approx((2.0 - 1.0) / 2.0, abs=1e-3)  # Δv / gauge 2.0 m


def test_it_sits_on_the_slope_as_the_pybullet_vehicle_does():
    v = _drive("ramp", (3.0, 3.0), 12.0)
    ramp = v.truth()
    start_z = float(v.scenario.heightmap.height_at(v.scenario.start.x_m, v.scenario.start.y_m))
    # 12 s at 3 m/s up the ramp's climb (measured 2026-12-24: 4.3 m up, pitch −13.8°): nose up is negative
    # pitch (the body's y axis points left), as pybullet reports it
    assert ramp.rpy_rad[1] < math.radians(-8.0) and ramp.position_m[2] - start_z > 3.0
    q = quaternion_from_rpy(0.1, -0.2, 0.3)
    r = rotation_from_quaternion(q)
    # Rz(0.3) Ry(−0.2) Rx(0.1): the body x axis's world z is −sin(pitch) = sin(0.2)
    assert r[2, 0] == pytest.approx(math.sin(0.2)) and np.allclose(r @ r.T, np.eye(3))


def test_the_kinematic_world_has_no_lidar():
    from sim_bridge.sim_config import LidarConfig

    sc = make_scenario("base", extent_m=100.0)
    with pytest.raises(ValueError, match="the kinematic world has no LiDAR"):
        SimulatedVehicle(sc, SimConfig(terrain=TerrainConfig(extent_m=100.0)), load_database(),
                         lidar_config=LidarConfig(), world="kinematic")
