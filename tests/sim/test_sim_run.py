"""`offroad sim` end to end: the MCAP file holds every channel at rate × duration, Foxglove-typed."""

from __future__ import annotations

import json

import numpy as np
import pytest
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from mcap.reader import make_reader

from offroad.main import main

DURATION_S = 3


def _write_config(tmp_path, extra: str = "") -> str:
    f = tmp_path / "small.toml"
    f.write_text("[terrain]\nextent_m = 100.0\n" + extra)
    return str(f)


def _read(path):
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        counts = {summary.channels[cid].topic: n for cid, n in summary.statistics.channel_message_counts.items()}
        schemas = {summary.channels[cid].topic: summary.schemas[summary.channels[cid].schema_id].name
                   for cid in summary.channels}
        encodings = {c.topic: c.message_encoding for c in summary.channels.values()}
        messages = {}
        for _, channel, message in reader.iter_messages():
            messages.setdefault(channel.topic, []).append(message)
    return counts, schemas, encodings, messages


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sim")
    out = tmp / "run.mcap"
    rc = main(["sim", "--scenario", "ramp", "--duration", str(DURATION_S), "--out", str(out),
               "--config", _write_config(tmp), "--no-progress"])
    assert rc == 0
    return _read(out)


def test_every_channel_holds_rate_times_duration_messages(recorded):
    counts, _, _, _ = recorded
    expected = {
        "/lidar/points": 10 * DURATION_S,  # 10 Hz × 3 s = 30
        "/gnss/fix": 10 * DURATION_S,
        "/gnss/status": 10 * DURATION_S,
        "/imu": 100 * DURATION_S,  # 300
        "/odometry/tracks": 50 * DURATION_S,  # 150
        "/ground_truth/pose": 100 * DURATION_S,
        "/tf": 100 * DURATION_S,
        "/tf_static": 2, "/route": 1, "/route/scene": 1, "/ground_truth/terrain": 1,  # base_link -> lidar, -> gnss
        "/perception/maps": 10 * DURATION_S,  # one map stack per scan
        "/perception/map_info": 10 * DURATION_S,
    }
    assert counts == expected


def test_channels_carry_foxglove_schemas(recorded):
    _, schemas, encodings, _ = recorded
    assert schemas["/lidar/points"] == "foxglove.PointCloud"
    assert schemas["/gnss/fix"] == "foxglove.LocationFix"
    assert schemas["/ground_truth/pose"] == "foxglove.PoseInFrame"
    assert schemas["/tf"] == "foxglove.FrameTransforms" and schemas["/tf_static"] == "foxglove.FrameTransform"
    assert schemas["/ground_truth/terrain"] == "foxglove.Grid"
    assert schemas["/perception/maps"] == "foxglove.Grid" and schemas["/perception/map_info"] == "offroad.MapInfo"
    assert encodings["/imu"] == "json" and schemas["/imu"] == "offroad.Imu"
    assert encodings["/lidar/points"] == "protobuf"


def test_messages_decode_to_plausible_measurements(recorded):
    _, _, _, messages = recorded
    cloud = PointCloud.FromString(messages["/lidar/points"][5].data)
    pts = np.frombuffer(cloud.data, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("ring", "u1")])
    assert cloud.point_stride == 13 and len(pts) > 30_000  # most of 65,536 rays return
    assert np.all(np.isfinite(pts["x"])) and pts["ring"].max() == 63
    fix = LocationFix.FromString(messages["/gnss/fix"][0].data)
    assert fix.latitude == pytest.approx(40.06, abs=0.01)  # ramp's origin: 40.05 + 0.01, within 100 m
    imu = json.loads(messages["/imu"][-1].data)
    assert imu["linear_acceleration_mps2"][2] == pytest.approx(9.81, abs=1.5)  # gravity, plus the ride
    times = [m.log_time for m in messages["/imu"]]
    assert np.all(np.diff(times) == 10_000_000)  # exactly 10 ms apart
    route = json.loads(messages["/route"][0].data)
    assert route["utm_zone"] == 46 and len(route["latitude_deg"]) == len(route["x_m"])


def test_gnss_outage_removes_exactly_its_fixes(tmp_path):
    out = tmp_path / "outage.mcap"
    cfg = _write_config(tmp_path, "[[gnss.outages]]\nstart_s = 0.5\nduration_s = 1.0\n")
    assert main(["sim", "--scenario", "base", "--duration", "2", "--out", str(out), "--config", cfg,
                 "--no-progress"]) == 0
    counts, _, _, messages = _read(out)
    assert counts["/gnss/status"] == 20  # 10 Hz × 2 s, reported with or without a fix
    assert counts["/gnss/fix"] == 20 - 10  # the 1 s outage at 10 Hz removes 10 fixes
    status = [json.loads(m.data)["fix_name"] for m in messages["/gnss/status"]]
    assert status[5:15] == ["NO_FIX"] * 10 and status[4] == "RTK_FIXED"


def test_malformed_map_inputs_are_counted_not_fatal(tmp_path, monkeypatch):
    """Fault injection: every second scan's ego state is malformed; the loop goes on and counts them."""
    import sim_bridge.sim_runner as runner
    from perception.ego_state import MapInputError
    from sim_bridge.sim_config import SimConfig, TerrainConfig
    from sim_bridge.terrain.registry import make_scenario

    real, calls = runner.ego_from_truth, []

    def flaky(*args):
        calls.append(1)
        if len(calls) % 2 == 0:
            raise MapInputError("ego position_m is not finite: [nan nan nan]")
        return real(*args)

    monkeypatch.setattr(runner, "ego_from_truth", flaky)
    out = tmp_path / "flaky.mcap"
    summary = runner.run_sim(make_scenario("base", extent_m=100.0), SimConfig(terrain=TerrainConfig(extent_m=100.0)),
                             1.0, out, progress=False)
    assert summary.lidar_scans == 10 and summary.map_rejections == 5  # 10 scans in 1 s, every second one bad
    counts, _, _, _ = _read(out)
    assert counts["/lidar/points"] == 10 and counts["/perception/maps"] == 5  # no scan lost, 5 maps built
    assert "(5 scans rejected)" in summary.line()
