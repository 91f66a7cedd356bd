"""`offroad demo`: two scenarios driven to the goal by the controller over CAN, without a safety stop."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader

from lab.harness.demo_runner import run_demo
from offroad.main import main
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from vehicle.runtime.realtime_loop import blas_threads

EXTENT_M = 100.0


@pytest.mark.parametrize("name, weights", [("ramp", "adaptive"), ("cross", "fixed")])
def test_scenario_reaches_the_goal_without_a_safety_stop(name, weights, tmp_path):
    s = make_scenario(name, extent_m=EXTENT_M)
    cfg = SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M), lidar=LidarConfig(azimuth_steps=512))
    before = blas_threads()
    summary = run_demo(s, cfg, tmp_path, max_s=90.0, progress=False, weight_mode=weights)
    assert summary.goal_reached_s is not None, summary.line()
    # driven in the onboard process's BLAS setup (one thread, as `offroad run`), the test's own back after
    assert summary.blas_threads == 1 and blas_threads() == before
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
    if weights == "fixed":
        assert summary.weights == "fixed" and "/planning/weights" not in topics
        return
    assert {"/planning/prediction", "/planning/weights"} <= topics
    # the paper's planner: the network predicted, the learner solved (10 Hz over ~25 s: > 100 solves),
    # and the planner planned with the learned weights — the last plans' weights are a solution's
    assert summary.weights == "adaptive" and summary.weight_solves > 100, summary.line()
    assert sum(summary.learned_weights) == pytest.approx(1.0) and summary.weight_failures < summary.weight_solves
    solved, planned = set(), []
    with open(summary.log_files[0], "rb") as fh:
        for _, channel, message in make_reader(fh).iter_messages(topics=["/planning/weights", "/planning/plan"]):
            record = json.loads(message.data)
            if channel.topic == "/planning/weights" and record["ok"]:
                solved.add(tuple(record["weights"]))
            elif channel.topic == "/planning/plan":
                planned.append(tuple(record["weights"]))
    assert planned[-1] in solved
    # the drive's mean: over the plans made with learned weights (each a solution's: the default low-pass is off)
    learned = np.array([w for w in planned if w in solved])
    assert len(learned) > 100
    np.testing.assert_allclose(summary.mean_learned_weights, learned.mean(axis=0), atol=1e-9)


def test_an_unknown_scenario_is_refused_before_anything_runs(tmp_path, capsys):
    assert main(["demo", "--scenario", "moon", "--out", str(tmp_path)]) == 2
    assert "moon" in capsys.readouterr().err


def test_the_demo_learner_configuration_reaches_the_planner_and_a_bad_one_is_refused(tmp_path, capsys):
    from lab.harness.demo_runner import demo_config
    from planning.weights.weight_config import WeightConfig

    learner = WeightConfig(candidate_set="drivable", drivable_sample=64)
    config = demo_config("primitives", "adaptive", learner=learner)
    assert config.planner.learner == learner and config.planner.weight_mode == "adaptive"
    assert demo_config("primitives", "adaptive").planner.learner == WeightConfig()  # None: the onboard default
    bad = tmp_path / "learner.toml"
    bad.write_text('candidate_set = "everything"\n')
    assert main(["demo", "--learner", str(bad), "--out", str(tmp_path)]) == 2  # refused before anything runs
    err = capsys.readouterr().err
    assert "learner.toml" in err and "candidate_set" in err


def test_facing_away_from_the_route_the_vehicle_turns_on_the_spot_then_drives_to_the_goal(tmp_path):
    # `base` started with the nose 1.6 rad (92°) left of the route: the plan is a turn on the spot
    # (planning/pivot_turn.py: tracks at ∓0.5 m/s) until it faces the route 6 m ahead, then the primitives.
    # Forward arcs alone (|κ| ≤ 0.1 /m) would swing 10 m wide of the route first.
    import dataclasses

    import numpy as np
    from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame

    s = make_scenario("base", extent_m=EXTENT_M)
    s = dataclasses.replace(s, start=dataclasses.replace(s.start, yaw_rad=s.start.yaw_rad + 1.6))
    cfg = SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M), lidar=LidarConfig(azimuth_steps=512))
    summary = run_demo(s, cfg, tmp_path, max_s=60.0, progress=False)
    assert summary.goal_reached_s is not None and not summary.stopped_by_safety, summary.line()
    pivots, poses = [], []
    with open(summary.log_files[0], "rb") as fh:
        for _, channel, message in make_reader(fh).iter_messages(topics=["/planning/plan", "/ground_truth/pose"]):
            if channel.topic == "/planning/plan" and json.loads(message.data)["mode"] == "pivot":
                pivots.append(message.log_time)
            elif channel.topic == "/ground_truth/pose":
                q = PoseInFrame.FromString(message.data).pose
                poses.append((message.log_time, q.position.x, q.position.y,
                              2.0 * np.arctan2(q.orientation.z, q.orientation.w)))  # yaw of a level vehicle
    # 1.6 rad less the 5° it stops short of, at ≤ 0.5 rad/s: ≥ 3.0 s of turn plans, every 0.1 s
    assert len(pivots) >= 30 and pivots[0] <= 2_000_000_000  # from the start (engaged at 1 s)
    during = np.array([p for p in poses if p[0] <= pivots[-1]])
    moved = np.hypot(during[:, 1] - s.start.x_m, during[:, 2] - s.start.y_m).max()
    turned = np.angle(np.exp(1j * (during[-1, 3] - during[0, 3])))
    assert moved < 0.5  # on the spot: the centre stays within half a metre
    assert -1.6 <= turned < -1.2  # turned right, towards the route (most of the 1.6 rad by the last turn plan)


def test_the_simulator_configurations_maps_are_the_onboard_map_builders(tmp_path):
    # A [maps] setting in the simulator's TOML used to reach `offroad sim` alone; the demo's onboard builder kept
    # the defaults. A 1 s drive with min_points_for_variance = 3 records that setting as its run context
    # (/perception/map_config, what `offroad replay` rebuilds with), and its map stacks were built with it: the
    # recorded M_r of its first scan is the rebuild's with the setting, and not the default's: there a fine cell
    # holding one point reads its variance, 0; here it reads a coarser cell's spread.
    from foundation.mcap.run_context import MAP_CONFIG
    from lab.harness.demo_runner import demo_config
    from lab.maps.map_replay import replay_frame
    from perception.map_config import MapConfig

    maps = MapConfig.model_validate({"statistics": {"min_points_for_variance": 3}})
    cfg = SimConfig(terrain=TerrainConfig(extent_m=EXTENT_M), lidar=LidarConfig(azimuth_steps=512), maps=maps)
    assert demo_config(maps=maps).maps == maps and demo_config().maps == MapConfig()
    run_demo(make_scenario("base", extent_m=EXTENT_M), cfg, tmp_path, max_s=1.0, progress=False)
    (path,) = sorted(tmp_path.glob("*.mcap"))
    with open(path, "rb") as f:
        recorded = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=[MAP_CONFIG])]
    assert len(recorded) == 1 and MapConfig.model_validate(recorded[0]) == maps
    frame = replay_frame(path, 0)  # rebuilt with the recorded configuration
    onboard = frame.recorded_layers["roughness_m2"]
    np.testing.assert_allclose(frame.stack.roughness_m2, onboard, atol=1e-6)
    single = frame.stack.binned.levels[0].count == 1
    assert single.sum() > 50  # the far field's sparse cells
    assert np.mean(onboard[single] > 0) > 0.9  # the default would give exactly 0 in all of them
