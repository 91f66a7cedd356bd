"""SimulatedVehicle's ground truth is read from pybullet once per physics state and shared read-only."""

import numpy as np
import pytest

from can_dbc.database import load_database
from sim_bridge.sim_config import SimConfig, TerrainConfig
from sim_bridge.simulated_vehicle import SimulatedVehicle
from sim_bridge.terrain.registry import make_scenario


@pytest.fixture(scope="module")
def vehicle():
    scenario = make_scenario("base", extent_m=60.0)
    with SimulatedVehicle(scenario, SimConfig(terrain=TerrainConfig(extent_m=60.0)), load_database()) as v:
        yield v


def test_the_truth_is_read_again_after_each_physics_step(vehicle):
    before = vehicle.truth()
    assert vehicle.truth() is before  # no step between: the same reading
    for a in (before.position_m, before.velocity_mps, before.rpy_rad):
        with pytest.raises(ValueError):  # shared between its readers, so nobody may change it
            a[0] = 0.0
    steps = vehicle.world.steps
    vehicle.step(0)  # one 10 ms control period: two 5 ms physics steps
    assert vehicle.world.steps == steps + 2
    after = vehicle.truth()
    assert after is not before
    # pybullet's own reading of the new state, bypassing the cache
    direct = vehicle.world.vehicle.truth()
    assert np.array_equal(after.position_m, direct.position_m)
    assert np.array_equal(after.quaternion_xyzw, direct.quaternion_xyzw)
    assert after.track_speed_left_mps == direct.track_speed_left_mps
