"""The simulated human drives the simulated vehicle in MANNED mode, by its hidden weights."""

import numpy as np
import pytest

from can_dbc.database import load_database
from can_dbc.values import DriveMode
from sim_bridge.human.human_config import HumanConfig
from sim_bridge.human.human_driver import HumanDriver
from sim_bridge.sim_config import SimConfig, TerrainConfig
from sim_bridge.simulated_vehicle import SimulatedVehicle
from sim_bridge.terrain.registry import make_scenario
from sim_bridge.terrain.scenario import TerrainClass

EXTENT_M = 100.0


def _drive(name: str, config: HumanConfig = HumanConfig(), seconds: float = 45.0):
    s = make_scenario(name, extent_m=EXTENT_M)
    offsets, classes = [], []
    with SimulatedVehicle(s, SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M)), load_database(),
                          mode=DriveMode.MANNED) as vehicle:
        human = HumanDriver(s, config)
        for k in range(int(seconds * 100)):
            truth = vehicle.truth()
            vehicle.driver_targets = human.step(truth, k * 10_000_000)
            vehicle.step(k * 10_000_000)
            if k % 10 == 0:
                offsets.append(human.frame.project(*truth.position_m[:2])[1])
                classes.append(int(s.class_at(*truth.position_m[:2])))
            if human.finished:
                break
        goal_gap = float(np.hypot(*(vehicle.truth().position_m[:2] - s.route_xy_m[-1])))
    return human, np.array(offsets), np.array(classes), goal_gap, k / 100


def test_on_flat_ground_the_human_keeps_to_the_route_and_stops_on_the_goal():
    human, offsets, _, goal_gap, t = _drive("base")
    assert human.finished and goal_gap < 2.0  # stood within 1 m of the route's end (+ the body's reach)
    assert t < 30.0  # 60 m at up to 5 m/s with a 0.8 m/s² start and stop
    assert np.median(np.abs(offsets)) < 0.5  # deviation weighs: on the route
    assert abs(len(human.decisions) - t / 0.5) <= 2  # a decision every 0.5 s


def test_on_the_ramp_a_height_averse_human_takes_the_gentle_line():
    # ramp class weights (0.879, 0.085, 0.007, 0.028): height dominates; the gentle line is 15 m north
    # (on this 100 m terrain the gentle slope runs to the route's end, so the human stops at the end of the
    # route beside the goal, still on its line: only "finished" — along the route — is asserted)
    human, offsets, classes, _, _ = _drive("ramp")
    assert human.finished
    on_ramp = classes == TerrainClass.RAMP
    assert on_ramp.any() and np.max(offsets[on_ramp]) > 6.0  # moved well north over the slope
    assert {d.terrain_class for d in human.decisions} >= {TerrainClass.BASE, TerrainClass.RAMP}
    ramp_w = [d.weights for d in human.decisions if d.terrain_class == TerrainClass.RAMP][0]
    assert ramp_w == pytest.approx((0.879, 0.085, 0.007, 0.028), rel=1e-2)  # the hidden row, recorded


def test_a_deviation_averse_human_on_the_same_ramp_stays_on_the_route():
    weights = dict(HumanConfig().weights, ramp=(0.01, 0.01, 0.97, 0.01))
    _, offsets, classes, goal_gap, _ = _drive("ramp", HumanConfig(weights=weights))
    assert goal_gap < 2.0 and np.max(np.abs(offsets[classes == TerrainClass.RAMP])) < 2.0
