"""Every command's log opens in Foxglove's 3D panel (issue #38): a demo log (`offroad demo`'s runner, short,
lockstep, with the network and the weight learner), an `offroad run` log (the real command on a virtual bus
with no vehicle: its start records) and an `offroad sim` log, read back. Each channel's schema is a
Foxglove schema (and decodes as one) or one of our JSON Schemas named in docs/foxglove.md (and its message
has only the schema's fields); every frame id any message uses resolves to `map` through /tf and
/tf_static at that message's own time."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform

from lab.harness.demo_runner import run_demo
from offroad.main import main
from sim_bridge.sim_config import LidarConfig, SimConfig, TerrainConfig
from sim_bridge.terrain.registry import make_scenario
from tests.logging.foxglove_checks import TransformTree, check_log, decoded, read_log

LAYOUT = Path(__file__).resolve().parents[2] / "deploy" / "foxglove" / "offroad.json"


@pytest.fixture(scope="module")
def demo_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    cfg = SimConfig(terrain=TerrainConfig(extent_m=100.0), lidar=LidarConfig(azimuth_steps=512))
    summary = run_demo(make_scenario("ramp", extent_m=100.0), cfg, out, max_s=6.0, progress=False,
                       weight_mode="adaptive")
    assert len(summary.log_files) == 1
    return read_log(summary.log_files[0])


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    route = tmp / "route.csv"
    route.write_text("lat,lon\n36.0,-115.0\n36.0005,-115.0\n")  # ~55 m north
    cfg = tmp / "run.toml"
    cfg.write_text(f'[can]\ninterface = "virtual"\nchannel = "foxglove-test"\n[route]\nfile = "{route}"\n'
                   f'[planner]\nkind = "route"\n[log]\ndirectory = "{tmp / "logs"}"\nfsync = false\n')
    assert main(["run", "--config", str(cfg), "--duration", "0.3"]) == 0
    files = sorted((tmp / "logs").glob("*.mcap"))
    assert len(files) == 1
    return read_log(files[0])


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sim")
    (tmp / "small.toml").write_text("[terrain]\nextent_m = 100.0\n[lidar]\nazimuth_steps = 512\n")
    out = tmp / "sim.mcap"
    assert main(["sim", "--scenario", "ramp", "--duration", "1", "--out", str(out), "--config",
                 str(tmp / "small.toml"), "--no-progress"]) == 0
    return read_log(out)


def test_a_demo_log_draws_the_vehicle_maps_plan_candidates_and_prediction(demo_log):
    used = check_log(demo_log)
    schemas = {topic: entry[1] for topic, entry in demo_log.items()}
    expected = {"/tf": "foxglove.FrameTransforms", "/tf_static": "foxglove.FrameTransform",
                "/gnss/fix": "foxglove.LocationFix", "/lidar/points": "foxglove.PointCloud",
                "/perception/maps": "foxglove.Grid", "/route/scene": "foxglove.SceneUpdate",
                "/planning/plan_scene": "foxglove.SceneUpdate", "/planning/candidates": "foxglove.SceneUpdate",
                "/planning/prediction_scene": "foxglove.SceneUpdate", "/safety/state": "offroad.SafetyState",
                "/planning/weights": "offroad.WeightSolution"}  # /runtime/timing: the real-time loop's only
    assert {t: schemas.get(t) for t in expected} == expected
    # drawn in: map (maps, scenes, poses), lidar (the clouds), gnss (the fixes); the tree: REP-105's chain
    assert set(used) == {"map", "lidar", "gnss"}
    tree = TransformTree(demo_log)
    assert {child: {p for _, p in edges} for child, edges in tree.edges.items()} == {
        "odom": {"map"}, "base_link": {"odom"}, "lidar": {"base_link"}, "gnss": {"base_link"}}
    # /tf at the loop's rate once the estimator is up: one per /estimator/pose (both every initialised cycle)
    assert len(demo_log["/tf"][3]) == len(demo_log["/estimator/pose"][3]) > 100  # > 1 s of 100 Hz cycles
    # one cloud per map stack the planner built (point_cloud_every = 1 in the demo)
    assert len(demo_log["/lidar/points"][3]) == len(demo_log["/perception/maps"][3])
    candidates = decoded("protobuf", "foxglove.SceneUpdate", demo_log["/planning/candidates"][3][-1])
    lines = candidates.entities[0].lines
    assert 1 < len(lines) <= 120  # the lowest-cost ones, at most MAX_DRAWN_CANDIDATES
    assert (lines[0].color.r, lines[0].color.g) == (0.0, 1.0)  # the lowest f: green
    assert (lines[-1].color.r, lines[-1].color.g) == (1.0, 0.0)  # the highest drawn: red
    state = json.loads(demo_log["/safety/state"][3][-1].data)
    assert state["state"] == "ENGAGED" and state["state_code"] == 1  # GateState.ENGAGED == 1, plottable


def test_a_run_log_carries_the_frames_and_the_route(run_log):
    used = check_log(run_log)
    schemas = {topic: entry[1] for topic, entry in run_log.items()}
    assert schemas["/tf_static"] == "foxglove.FrameTransform" and schemas["/route/scene"] == "foxglove.SceneUpdate"
    statics = {(m.parent_frame_id, m.child_frame_id) for m in
               (FrameTransform.FromString(x.data) for x in run_log["/tf_static"][3])}
    assert statics == {("base_link", "lidar"), ("base_link", "gnss")}
    assert used["map"] == 1  # the route scene; no vehicle on the bus: no estimate, so no /tf yet


def test_a_sim_log_resolves_every_frame(sim_log):
    used = check_log(sim_log)
    assert set(used) == {"map", "lidar", "gnss"}
    assert len(sim_log["/tf"][3]) == 100  # the true pose at 100 Hz for 1 s


def test_the_layout_names_only_channels_the_logs_carry(demo_log):
    layout = json.loads(LAYOUT.read_text())
    panels = layout["configById"]
    kinds = {key.split("!")[0] for key in panels}
    assert {"3D", "map", "Plot", "StateTransitions", "RawMessages"} <= kinds
    three_d = next(v for k, v in panels.items() if k.startswith("3D!"))
    assert three_d["followTf"] == "base_link"
    for topic in three_d["topics"]:
        assert topic in demo_log, topic
    lockstep_absent = {"/runtime/timing"}  # written by the real-time loop of `offroad run` only
    for key, panel in panels.items():
        for path in panel.get("paths", []):
            topic = path["value"].split(".")[0]
            assert topic in demo_log or topic in lockstep_absent, f"{key}: {path['value']}"
