"""The sources: UDP over 127.0.0.1 from the simulator's sender, and the in-process path, give the same frame."""

import socket
import time

import numpy as np
import pytest

from sim_bridge.lidar_packets import LidarUdpSender, encode_scan
from tests.pointcloud.conftest import calibration_of
from tests.pointcloud.packet_quantisation import AZIMUTH_QUANTUM_RAD, FLOAT32_SLACK_M, RANGE_QUANTUM_M
from vehicle.pointcloud import (
    Hdl64Decoder,
    InProcessPointCloudSource,
    PointCloudFrame,
    PointCloudStats,
    UdpPointCloudSource,
)


def _wait_for_frame(source, now_ns, timeout_s=5.0):
    """Poll until a frame arrives (the receive thread runs beside us) or the deadline passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        frame = source.poll(now_ns)
        if frame is not None:
            return frame
        time.sleep(0.005)
    return None


@pytest.fixture
def udp_source(ramp_scans):
    cfg, _ = ramp_scans[1024]
    with UdpPointCloudSource(0, calibration=calibration_of(cfg)) as source:  # port 0: any free port
        yield source


@pytest.mark.parametrize("period_s", [None, 0.05])  # burst, and paced over 50 ms
def test_udp_delivers_the_frame_the_in_process_path_delivers(ramp_scans, udp_source, period_s):
    cfg, scan = ramp_scans[1024]
    in_process = InProcessPointCloudSource()
    in_process.push(PointCloudFrame(scan.stamp_ns, scan.points_sensor, scan.ring))
    with LidarUdpSender(port=udp_source.port, revolution_period_s=period_s) as sender:
        assert sender.send_scan(scan, cfg) == 171 * 1206  # every packet of the revolution
    now_ns = scan.stamp_ns + 20_000_000  # the consumer polls 20 ms after the scan
    udp = _wait_for_frame(udp_source, now_ns)
    local = in_process.poll(now_ns)
    assert udp is not None and local is not None
    assert udp.complete and udp.stamp_ns == local.stamp_ns == scan.stamp_ns  # stamp is a whole µs: exact
    np.testing.assert_array_equal(udp.ring, local.ring)
    assert np.array_equal(udp.valid, local.valid)
    v = local.valid
    r = np.linalg.norm(local.points_sensor[v].astype(np.float64), axis=1)
    err = np.linalg.norm(udp.points_sensor[v].astype(np.float64) - local.points_sensor[v], axis=1)
    assert np.all(err <= RANGE_QUANTUM_M + r * AZIMUTH_QUANTUM_RAD + FLOAT32_SLACK_M)
    # and bit-for-bit what the decoder makes of the same packets without a socket
    dec = Hdl64Decoder(calibration_of(cfg))
    for p in encode_scan(scan, cfg, scan.stamp_ns):
        dec.add_packet(p)
    np.testing.assert_array_equal(udp.points_sensor, dec.pop_revolutions()[0].points_sensor)
    assert udp_source.stats == PointCloudStats(packets=171, frames=1)
    assert udp_source.poll(now_ns) is None  # handed over once


def test_udp_counts_garbage_and_keeps_receiving(ramp_scans, udp_source):
    cfg, scan = ramp_scans[1024]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for junk in (b"", b"\x00" * 1206, b"\xff" * 2000, b"hello"):  # all-zero 1206 bytes: block id 0x0000
            s.sendto(junk, ("127.0.0.1", udp_source.port))
    with LidarUdpSender(port=udp_source.port) as sender:
        sender.send_scan(scan, cfg)
    frame = _wait_for_frame(udp_source, scan.stamp_ns)
    assert frame is not None and frame.complete
    stats = udp_source.stats
    assert stats.malformed_packets == 4 and stats.packets == 4 + 171 and stats.frames == 1
    c = udp_source.decoder_counters
    # b"" (0 bytes), 2000 bytes (read as 1207: one byte more than a packet), 5 bytes -> wrong size; zeros -> block id
    assert (c.wrong_size, c.bad_block_id) == (3, 1)


def test_an_unpolled_frame_is_superseded_by_the_next(ramp_scans, udp_source):
    cfg, scan = ramp_scans[1024]
    with LidarUdpSender(port=udp_source.port) as sender:
        sender.send_scan(scan, cfg)
        deadline = time.monotonic() + 5.0
        while udp_source.stats.frames < 1 and time.monotonic() < deadline:
            time.sleep(0.005)
        later = type(scan)(scan.stamp_ns + 100_000_000, scan.ranges_m, scan.points_sensor, scan.ring)
        sender.send_scan(later, cfg)
    deadline = time.monotonic() + 5.0
    while udp_source.stats.frames < 2 and time.monotonic() < deadline:
        time.sleep(0.005)
    frame = udp_source.poll(later.stamp_ns)
    assert frame.stamp_ns == scan.stamp_ns + 100_000_000  # the newer one
    assert udp_source.stats.superseded_frames == 1 and udp_source.stats.frames == 2


def test_udp_close_is_idempotent_and_stops_the_thread(ramp_scans):
    cfg, _ = ramp_scans[1024]
    source = UdpPointCloudSource(0, calibration=calibration_of(cfg))
    assert source.receiving
    source.close()
    source.close()
    assert not source.receiving and source.poll(0) is None


def test_udp_refuses_a_port_in_use(ramp_scans, udp_source):
    cfg, _ = ramp_scans[1024]
    with pytest.raises(OSError):
        UdpPointCloudSource(udp_source.port, calibration=calibration_of(cfg))


def _frame(stamp_ns, n=4, complete=True):
    return PointCloudFrame(stamp_ns, np.zeros((n, 3), np.float32), np.zeros(n, np.uint8), complete=complete)


def test_in_process_source_hands_over_the_newest_frame_once():
    src = InProcessPointCloudSource()
    assert src.poll(0) is None
    src.push(_frame(1))
    src.push(_frame(2, complete=False))
    assert src.poll(5).stamp_ns == 2  # the newer one
    assert src.poll(6) is None
    assert src.stats == PointCloudStats(frames=2, incomplete_frames=1, superseded_frames=1)
    src.close()
    src.push(_frame(3))
    assert src.poll(7) is None  # closed: nothing more
    with pytest.raises(TypeError, match="PointCloudFrame"):
        src.push("not a frame")


@pytest.mark.parametrize("kwargs, message", [
    (dict(points_sensor=np.zeros((4, 3), np.float64)), "N × 3 float32"),
    (dict(points_sensor=np.zeros((4, 2), np.float32)), "N × 3 float32"),
    (dict(ring=np.zeros(3, np.uint8)), r"\(4,\) uint8"),
    (dict(ring=np.zeros(4, np.int64)), r"\(4,\) uint8"),
    (dict(intensity=np.zeros(4, np.float32)), "intensity must be None or"),
    (dict(stamp_ns=-1), "non-negative integer"),
    (dict(stamp_ns=1.5), "non-negative integer"),
])
def test_a_bad_frame_is_refused_where_it_is_made(kwargs, message):
    args = dict(stamp_ns=0, points_sensor=np.zeros((4, 3), np.float32), ring=np.zeros(4, np.uint8))
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        PointCloudFrame(**args)
