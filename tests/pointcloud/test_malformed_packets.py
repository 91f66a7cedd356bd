"""Malformed datagrams are counted by reason and dropped whole; they never raise or spoil a revolution."""

import struct

import numpy as np
import pytest

from sim_bridge.lidar_packets import encode_scan
from tests.pointcloud.conftest import calibration_of
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder, PacketStatus


def _corrupt(packet: bytes, offset: int, value: int, fmt: str = "<H") -> bytes:
    b = bytearray(packet)
    struct.pack_into(fmt, b, offset, value)
    return bytes(b)


@pytest.fixture(scope="module")
def good(ramp_scans):
    cfg, scan = ramp_scans[1024]
    return cfg, encode_scan(scan, cfg, scan.stamp_ns)


def test_each_malformation_is_rejected_with_its_reason(good):
    cfg, packets = good
    p = packets[10]
    cases = [
        (p[:-1], PacketStatus.WRONG_SIZE),  # 1205 bytes
        (p + b"\x00", PacketStatus.WRONG_SIZE),  # 1207 bytes
        (b"", PacketStatus.WRONG_SIZE),
        (_corrupt(p, 100, 0xEEFF), PacketStatus.BAD_BLOCK_ID),  # block 1 claims to be upper
        (_corrupt(p, 500, 0x1234), PacketStatus.BAD_BLOCK_ID),  # block 5 id garbage
        (_corrupt(p, 1002, 36000), PacketStatus.BAD_AZIMUTH),  # 360.00° is out of [0, 36000)
        (_corrupt(p, 1200, 3_600_000_000, "<I"), PacketStatus.BAD_TIMESTAMP),  # one hour of µs
    ]
    dec = Hdl64Decoder(calibration_of(cfg))
    for payload, reason in cases:
        assert dec.add_packet(payload) is reason
    c = dec.counters
    assert (c.packets, c.malformed) == (7, 7)
    assert (c.wrong_size, c.bad_block_id, c.bad_azimuth, c.bad_timestamp) == (3, 2, 1, 1)
    assert dec.pop_revolutions() == []


def test_malformed_packets_between_good_ones_change_nothing(good):
    cfg, packets = good
    (clean,) = _feed(Hdl64Decoder(calibration_of(cfg)), packets)
    rng = np.random.default_rng(11)
    noisy = []
    for p in packets:
        noisy.append(p)
        if rng.random() < 0.2:
            noisy.append(rng.bytes(int(rng.integers(0, 1500))))  # random garbage, any length
    dec = Hdl64Decoder(calibration_of(cfg))
    (rev,) = _feed(dec, noisy)
    np.testing.assert_array_equal(rev.points_sensor, clean.points_sensor)
    assert dec.counters.malformed == len(noisy) - len(packets) > 0  # every garbage datagram counted


def _feed(dec, packets):
    for p in packets:
        dec.add_packet(p)
    return dec.pop_revolutions()
