"""The source a LidarConfig makes: bind host / port honoured, garbage counted, frames as decoded.
Loopback only: every datagram goes to 127.0.0.1 or 127.0.0.2."""

import socket
import time

import numpy as np
import pydantic
import pytest

from sim_bridge.lidar_packets import encode_calibrated
from vehicle.pointcloud.configured_source import point_cloud_source
from vehicle.pointcloud.hdl64_decoder import PacketStatus
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.lidar_config import LidarConfig
from vehicle.pointcloud.udp_source import UdpPointCloudSource
from vehicle.pointcloud.velodyne_stream import StreamStatus, VelodyneStreamDecoder

STEPS = 240
STAMP_NS = 3_600_000_000_000 + 250_000_000  # 01:00:00.25


def _free_port(host="127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def _vlp16_packets(seed=5):
    cal = LaserCalibration.bundled("vlp16")
    r = np.random.default_rng(seed).uniform(3.0, 50.0, (16, STEPS))
    return cal, encode_calibrated(r, cal, STAMP_NS)  # 240 / 24 = 10 packets


def _send(packets, host, port):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for p in packets:
            s.sendto(p, (host, port))


def _wait_frame(source, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        frame = source.poll(STAMP_NS)
        if frame is not None:
            return frame
        time.sleep(0.005)
    return None


def test_each_garbage_datagram_is_counted_by_reason():
    cal, packets = _vlp16_packets()
    hdl = encode_calibrated(np.full((64, 6), 5.0), LaserCalibration.evenly_spaced("hdl64e", 2.0, -24.8), 0)[0]
    vlp32 = encode_calibrated(np.full((32, 12), 5.0), LaserCalibration.bundled("vlp32c"), 0)[0]
    factory = bytearray(packets[0])
    factory[1204] = 0x00  # no such return mode
    cases = [(b"", PacketStatus.WRONG_SIZE), (packets[0][:1000], PacketStatus.WRONG_SIZE),
             (hdl, PacketStatus.BAD_BLOCK_ID),  # block 1 is 0xDDFF: an HDL-64E lower block
             (vlp32, StreamStatus.WRONG_MODEL),  # product id 0x28 to a VLP-16 decoder
             (bytes(factory), StreamStatus.BAD_FACTORY)]
    dec = VelodyneStreamDecoder(cal, STEPS)
    for payload, reason in cases:
        assert dec.add_packet(payload) == reason
    c = dec.counters
    assert (c.packets, c.malformed) == (5, 5)
    assert (c.wrong_size, c.bad_block_id, c.wrong_model, c.bad_factory) == (2, 1, 1, 1)
    # garbage between the good packets changes nothing and is all counted
    rng = np.random.default_rng(6)
    noisy = []
    for p in packets:
        noisy += [p, rng.bytes(int(rng.integers(0, 1500)))]
    clean = VelodyneStreamDecoder(cal, STEPS)
    for p in packets:
        clean.add_packet(p)
    for p in noisy:
        dec.add_packet(p)
    (a,), (b,) = clean.pop_revolutions(), dec.pop_revolutions()
    np.testing.assert_array_equal(a.points_sensor, b.points_sensor)
    assert dec.counters.malformed == 5 + len(packets)  # 10 random datagrams, every one rejected


def test_the_configured_port_and_host_are_bound_and_frames_arrive():
    cal, packets = _vlp16_packets()
    port = _free_port()
    cfg = LidarConfig(source="udp", model="vlp16", port=port, azimuth_steps=STEPS)
    assert cfg.host == "127.0.0.1"  # the default hears this computer only
    source = point_cloud_source(cfg)
    try:
        assert isinstance(source, UdpPointCloudSource) and (source.host, source.port) == ("127.0.0.1", port)
        _send([b"garbage"] + packets, "127.0.0.1", port)
        frame = _wait_frame(source)
        assert frame is not None and frame.complete and frame.points_sensor.shape == (16 * STEPS, 3)
        assert frame.stamp_ns == STAMP_NS // 1000 * 1000  # whole µs, hour recovered from the poll's clock
        s = source.stats
        assert (s.packets, s.malformed_packets, s.frames) == (11, 1, 1)  # 10 packets + 1 garbage datagram
    finally:
        source.close()
    assert point_cloud_source(LidarConfig(source="none")) is None


def test_a_source_bound_to_another_loopback_address_hears_only_that_address():
    port = _free_port()
    cfg = LidarConfig(source="udp", model="vlp16", host="127.0.0.2", port=port, azimuth_steps=STEPS)
    try:
        source = point_cloud_source(cfg)
    except OSError:
        pytest.skip("127.0.0.2 cannot be bound here")
    cal, packets = _vlp16_packets()
    try:
        assert (source.host, source.port) == ("127.0.0.2", port)
        _send(packets, "127.0.0.1", port)  # the right port, the wrong address: never reaches the source
        time.sleep(0.1)
        assert source.stats.packets == 0
        _send(packets, "127.0.0.2", port)
        assert _wait_frame(source) is not None and source.stats.packets == len(packets)
    finally:
        source.close()


def test_a_port_in_use_is_refused_at_start_and_bad_settings_by_the_model():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        with pytest.raises(OSError):
            point_cloud_source(LidarConfig(source="udp", model="vlp32c", port=taken.getsockname()[1]))
    assert LidarConfig(port=0).port == 0  # a free port, the source's .port (tests, a HIL rig)
    for bad in ({"port": -1}, {"port": 65536}, {"model": "hdl32e"}, {"return_mode": "both"},
                {"calibration_file": "calib.json"}, {"azimuth_steps": 8}, {"host": "bad host"}):
        with pytest.raises(pydantic.ValidationError):
            LidarConfig(**bad)
