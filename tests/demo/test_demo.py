"""`offroad demo`: two scenarios driven to the goal by the controller over CAN, without a safety stop."""

from __future__ import annotations

import pytest
from mcap.reader import make_reader

from sim_bridge.demo_runner import run_demo
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from vehicle.cli.main import main

EXTENT_M = 100.0


@pytest.mark.parametrize("name, planner", [("ramp", "primitives"), ("cross", "primitives")])
def test_scenario_reaches_the_goal_without_a_safety_stop(name, planner, tmp_path):
    s = make_scenario(name, extent_m=EXTENT_M)
    cfg = SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M), lidar=LidarConfig(azimuth_steps=512))
    summary = run_demo(s, cfg, tmp_path, max_s=90.0, progress=False, planner_name=planner)
    assert summary.goal_reached_s is not None, summary.line()
    assert not summary.stopped_by_safety, summary.safety_events
    assert summary.rx_rejections == 0
    # near the route: the costs may pick a line beside it, within the 3 m corridor of the end points
    assert summary.mean_route_deviation_m < 3.0
    assert 0.0 < summary.plan_ms_p50 < 100.0  # planned within the 10 Hz slot (speed: bench/bench_planner.py)
    transitions = [d for _, n, d in summary.safety_events if n == "transition"]
    assert transitions == ["DISENGAGED -> ENGAGED: engage request"]  # engaged once, never stopped
    with open(summary.log_files[0], "rb") as fh:
        topics = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert {"/can/rx", "/can/tx", "/estimator/state", "/perception/maps", "/lidar/points",
            "/ground_truth/pose", "/safety/state", "/planning/plan"} <= topics


def test_an_unknown_scenario_is_refused_before_anything_runs(tmp_path, capsys):
    assert main(["demo", "--scenario", "moon", "--out", str(tmp_path)]) == 2
    assert "moon" in capsys.readouterr().err
