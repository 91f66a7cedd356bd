"""The simulated human's speed follows the terrain: slower uphill than downhill, slower on rough ground."""

from types import SimpleNamespace

import numpy as np
import pytest

from sim_bridge.human.human_config import HumanConfig
from sim_bridge.human.human_driver import HumanDriver
from sim_bridge.human.terrain_speed import path_grades, terrain_speed
from sim_bridge.terrain.heightmap import Heightmap
from sim_bridge.terrain.scenario import Scenario, StartPose


def _line(grade: float, n: int = 11, step_m: float = 0.5):
    x = np.arange(n) * step_m
    return np.column_stack([x, np.zeros(n)]), grade * x


def test_a_climb_and_a_descent_are_told_apart():
    assert path_grades(*_line(0.2)) == pytest.approx((0.2, 0.0))  # every step rises 0.1 m over 0.5 m
    assert path_grades(*_line(-0.2)) == pytest.approx((0.0, 0.2))


def test_over_a_crest_each_part_is_averaged_over_all_steps():
    # 4 steps up at 0.3, then 4 down at 0.1: climb = 4·0.3/8 = 0.15, descent = 4·0.1/8 = 0.05
    xy = np.column_stack([np.arange(9.0), np.zeros(9)])
    z = np.concatenate([0.3 * np.arange(5), 1.2 - 0.1 * np.arange(1, 5)])
    assert path_grades(xy, z) == pytest.approx((0.15, 0.05))


def test_standing_and_off_map_steps_are_left_out():
    xy = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])  # the first step stands still
    z = np.array([0.0, 5.0, 5.2, np.nan])  # the last point is off the map
    assert path_grades(xy, z) == pytest.approx((0.2, 0.0))  # only the step 0 → 1 m remains: 0.2 / 1
    assert path_grades(xy[:2], z[:2]) == (0.0, 0.0)


def test_the_default_human_climbs_slowly_and_descends_nearly_at_cruise():
    c = HumanConfig()
    args = (c.uphill_slowdown, c.downhill_slowdown, c.roughness_slowdown_per_m)
    up = terrain_speed(c.cruise_speed_mps, c.min_speed_mps, 0.3, 0.0, 0.0, *args)
    down = terrain_speed(c.cruise_speed_mps, c.min_speed_mps, 0.0, 0.3, 0.0, *args)
    assert up == pytest.approx(5.0 / (1 + 4.0 * 0.3))  # 2.27 m/s
    assert down == pytest.approx(5.0 / (1 + 1.0 * 0.3))  # 3.85 m/s
    assert terrain_speed(5.0, 1.5, 0.0, 0.0, 0.1, *args) == pytest.approx(5.0 / (1 + 3.0 * 0.1))  # 3.85
    assert terrain_speed(5.0, 1.5, 2.0, 0.0, 0.0, *args) == 1.5  # 5 / 9 = 0.56 < the minimum


def _slope_scenario(grade: float, downhill: bool):
    """A plane rising to +x at ``grade``; the route runs along it up (or, ``downhill``, down) from the start."""
    n, cell = 301, 0.2
    x = np.arange(n) * cell
    h = np.tile(grade * x, (n, 1)).astype(np.float32)
    c = (n - 1) * cell / 2
    route = np.array([[5.0, c], [2 * c - 5.0, c]])
    yaw = 0.0
    if downhill:
        route, yaw = route[::-1].copy(), np.pi
    return Scenario("slope", Heightmap(h, cell), np.zeros(h.shape, np.uint8), route,
                    StartPose(route[0, 0], c, yaw), 40.05, 94.6)


def _first_target_speed(scenario) -> float:
    human = HumanDriver(scenario, HumanConfig(steering_noise_radps=0.0))
    start = scenario.start
    truth = SimpleNamespace(position_m=np.array([start.x_m, start.y_m, 0.0]),
                            rpy_rad=np.array([0.0, 0.0, start.yaw_rad]), velocity_mps=np.zeros(3))
    human.step(truth, 0)
    return human.decisions[0].speed_mps


def test_the_driver_decides_to_climb_slower_than_it_descends():
    up = _first_target_speed(_slope_scenario(0.2, downhill=False))
    down = _first_target_speed(_slope_scenario(0.2, downhill=True))
    # along the route every step rises (falls) 0.2; the plane's σ_z in a 0.4 m window of 0.2 m samples
    # is 0.2 · 0.2 / 2 = 0.02 m both ways: up 5 / (1 + 4·0.2) / 1.06 = 2.62, down 5 / (1 + 1·0.2) / 1.06 = 3.93
    assert up == pytest.approx(5.0 / 1.8 / 1.06, rel=0.02)
    assert down == pytest.approx(5.0 / 1.2 / 1.06, rel=0.02)
    assert up / down == pytest.approx(1.2 / 1.8, rel=0.02)  # the roughness factor cancels
