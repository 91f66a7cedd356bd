"""Raw packets into the run log, read back in order, and `offroad maps` rebuilding the maps from them.

The scene: a VLP-16 2 m above flat ground (the mount), ego at the world origin heading east, a straight
route. Every downward laser hits the ground at r = 2 m / sin(−elevation) (≤ 80 m: −1° would be 114.6 m and
stays no-return); the upward lasers and the horizontal one see nothing. Loopback only."""

import argparse
import math
import socket
import time

import numpy as np

from foundation.mcap.run_context import write_run_context
from lab.maps.map_replay import decoded_frames, replay_frame
from offroad.commands import maps as maps_command
from perception import map_channels
from perception.ego_state import EgoState, SensorMount
from perception.map_builder import MapBuilder, MapInputs
from perception.map_config import MapConfig
from sim_bridge.lidar_packets import encode_calibrated
from vehicle.logging.runtime_log import RuntimeLog
from vehicle.pointcloud.configured_source import point_cloud_source
from vehicle.pointcloud.lidar_config import LidarConfig, lidar_calibration
from vehicle.pointcloud.packet_channel import read_lidar_config, read_packets

STEPS = 480
HEIGHT_M = 2.0
T0_NS = 7 * 3_600_000_000_000 + 100_000_000  # 07:00:00.1 — the one clock of this test (sensor and log)


class _Clock:
    """A clock the test owns: every reading 1 µs after the previous, from T0_NS."""

    def __init__(self):
        self.t = T0_NS

    def __call__(self) -> int:
        self.t += 1000
        return self.t


def _ground_ranges(calibration):
    el = calibration.vert_correction_rad[calibration.laser_of_ring]  # rows are rings
    r = np.full((calibration.n_lasers, STEPS), np.nan)
    down = el < 0
    ranges = HEIGHT_M / np.sin(-el[down])
    r[down] = np.where(ranges <= 80.0, ranges, np.nan)[:, None]
    return r


def _record_a_run(tmp_path):
    port = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    port.bind(("127.0.0.1", 0))
    free = port.getsockname()[1]
    port.close()
    cfg = LidarConfig(source="udp", model="vlp16", port=free, azimuth_steps=STEPS, record_packets=True)
    calibration = lidar_calibration(cfg)
    packets = encode_calibrated(_ground_ranges(calibration), calibration, T0_NS)  # 480 / 24 = 20 packets
    clock = _Clock()
    log = RuntimeLog(tmp_path, prefix="run", fsync=False)
    route = np.column_stack([np.linspace(-10.0, 120.0, 40), np.zeros(40)])
    write_run_context(log, route, MapConfig(), clock(), "flat")
    source = point_cloud_source(cfg, log, clock_ns=clock)
    mount = SensorMount(np.array([0.0, 0.0, HEIGHT_M]))
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for p in packets + [b"not a packet"]:
                s.sendto(p, ("127.0.0.1", free))
        deadline, frame = time.monotonic() + 2.0, None
        while frame is None and time.monotonic() < deadline:
            frame = source.poll(clock())
            time.sleep(0.002)
        assert frame is not None
        while source.stats.packets < len(packets) + 1 and time.monotonic() < deadline:
            time.sleep(0.002)
        now = clock()
        ego = EgoState(np.zeros(3), 0.0, 0.0, 0.0, np.zeros(2))
        stack = MapBuilder(MapConfig(), mount).step(MapInputs(frame.points_sensor, ego, route), now)
        map_channels.write_maps(log, stack, mount, frame.stamp_ns, 1.0, now)  # what the planner slot records
    finally:
        source.close()
        log.close()
    (path,) = log.files
    return path, cfg, packets, stack


def test_packets_are_recorded_with_receive_times_and_read_back_in_order(tmp_path):
    path, cfg, packets, _ = _record_a_run(tmp_path)
    records = list(read_packets(path))
    assert [p for _, p in records] == packets + [b"not a packet"]  # every datagram as it arrived, garbage too
    times = [t for t, _ in records]
    assert times == sorted(times) and times[0] > T0_NS  # receive times on the log's clock, increasing
    config, calibration = read_lidar_config(path)
    assert config == cfg  # recorded once, at the start
    assert calibration.source == "bundled:VLP-16.yml" and calibration.n_lasers == 16
    (frame,) = decoded_frames(path)
    assert frame.complete and frame.stamp_ns == T0_NS  # the packets' 07:00:00.1, hour from the receive time


def test_offroad_maps_rebuilds_the_recorded_maps_from_the_packets(tmp_path):
    path, _, _, recorded = _record_a_run(tmp_path)
    replay = replay_frame(path, 0)
    assert (replay.frame, replay.frames_in_file) == (0, 1)
    for name in ("elevation_m", "roughness_m2", "obstacle", "potential"):  # the same points: the same maps
        np.testing.assert_array_equal(replay.stack.layer(name), recorded.layer(name))
    np.testing.assert_array_equal(replay.recorded_layers["elevation_m"],
                                  recorded.layer("elevation_m").astype(np.float32))
    # flat ground at the footprint: every fine cell the lasers hit has elevation ≈ 0 (range rounding 1 mm
    # · sin 15° and 0.0057° · 80 m · cos … : well under 1 cm)
    seen = replay.stack.observed_level == 1
    assert seen.sum() > 100 and np.nanmax(np.abs(replay.stack.layer("elevation_m")[seen])) < 0.01
    out = tmp_path / "maps.png"
    args = argparse.Namespace(recording=path, frame=0, out=out, force=False)
    assert maps_command.run(args) == 0 and out.stat().st_size > 0
    assert math.isfinite(float(replay.stack.guide_point_xy_m[0]))
