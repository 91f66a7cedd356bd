"""The HDL-64E packet byte by byte: what the encoder writes, and what the decoder reads from a packet built by hand."""

import math
import struct

import numpy as np
import pytest

from sim_bridge.lidar_packets import DEFAULT_INTENSITY, encode_scan, packets_per_scan
from sim_bridge.sim_config import LidarConfig
from tests.pointcloud.conftest import hand_scan
from vehicle.pointcloud.hdl64_calibration import Hdl64Calibration
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder, PacketStatus
from vehicle.pointcloud.hdl64_packet import (
    azimuth_rad_from_rotational_position,
    resolve_timestamp_ns,
    rotational_position_from_azimuth_rad,
    timestamp_us_of_hour,
)

N = 18  # 18 columns: 3 packets, 20° apart


def test_encoder_writes_every_field_where_the_hdl64e_has_it():
    ranges = np.full((64, N), np.nan)
    ranges[0, 0] = 10.0  # laser 0, column 0 (straight ahead): fired first
    ranges[31, 0] = 0.002  # one 2 mm unit
    ranges[32, 0] = 131.07  # the largest distance (65535 units)
    ranges[0, N - 1] = 2.5  # column 17 = φ 340° = α 20°: the second firing
    stamp_ns = 7 * 3_600_000_000_000 + 1_234_567_891  # 07:00:01.234567891
    packets = encode_scan(hand_scan(ranges), LidarConfig(azimuth_steps=N), stamp_ns)
    assert len(packets) == 3 == packets_per_scan(N)  # ceil(18 / 6)
    p = packets[0]
    assert len(p) == 1206  # 12 × 100 + 4 + 2
    assert p[0:2] == b"\xff\xee" and p[100:102] == b"\xff\xdd"  # upper block 0xEEFF, lower 0xDDFF, little-endian
    assert [p[200 * f:200 * f + 2] for f in range(6)] == [b"\xff\xee"] * 6
    assert [p[200 * f + 100:200 * f + 102] for f in range(6)] == [b"\xff\xdd"] * 6
    assert p[2:4] == b"\x00\x00" and p[102:104] == b"\x00\x00"  # firing 0: α = 0
    assert p[202:204] == (2000).to_bytes(2, "little")  # firing 1: α = 360°/18 = 20.00° = 2000 × 0.01°
    assert p[1002:1004] == (10000).to_bytes(2, "little")  # firing 5: α = 100°
    assert p[4:6] == (5000).to_bytes(2, "little") and p[6] == DEFAULT_INTENSITY  # 10 m / 2 mm = 5000
    assert p[4 + 31 * 3:6 + 31 * 3] == (1).to_bytes(2, "little")  # laser 31: 0.002 m = 1 unit
    assert p[104:106] == b"\xff\xff" and p[106] == DEFAULT_INTENSITY  # laser 32 (lower block, first): 65535
    assert p[7:9] == b"\x00\x00" and p[9] == 0  # laser 1: no return = distance 0, intensity 0
    assert p[204:206] == (1250).to_bytes(2, "little")  # laser 0 of firing 1: 2.5 m / 2 mm
    assert p[1200:1204] == (1_234_567).to_bytes(4, "little")  # µs since 07:00 (the 891 ns are truncated)
    assert p[1204:1206] == b"\x00\x00"  # status bytes: none sent
    assert packets[1][2:4] == (12000).to_bytes(2, "little")  # packet 1 starts at firing 6: α = 120°


def test_padding_repeats_the_last_azimuth_with_no_returns():
    n = 16  # 16 = 2 × 6 + 4: the last packet holds 4 real firings and 2 padding firings
    ranges = np.full((64, n), 5.0)
    packets = encode_scan(hand_scan(ranges), LidarConfig(azimuth_steps=n), 0)
    assert len(packets) == 3  # ceil(16 / 6)
    last = packets[2]
    alpha = [struct.unpack_from("<H", last, 200 * f + 2)[0] for f in range(6)]
    # firings 12..15 at α = k · 22.5° = 27000, 29250, 31500, 33750; padding repeats 33750
    assert alpha == [27000, 29250, 31500, 33750, 33750, 33750]
    for block in (8, 9, 10, 11):  # firings 4 and 5: both blocks' 32 distance/intensity records all zero
        assert last[100 * block + 4:100 * block + 100] == bytes(96)
    assert last[600 + 4:606] == (2500).to_bytes(2, "little")  # firing 3 is real: 5 m = 2500 units


def _hand_packet(alpha_units: int, distance_units: dict[int, int], timestamp_us: int) -> bytes:
    """One packet built with struct alone (not the encoder): every firing at ``alpha_units``; laser -> distance."""
    out = bytearray()
    for block in range(12):
        laser0 = 32 * (block % 2)
        out += struct.pack("<HH", 0xEEFF if block % 2 == 0 else 0xDDFF, alpha_units)
        for laser in range(laser0, laser0 + 32):
            d = distance_units.get(laser, 0) if block < 2 else 0
            out += struct.pack("<HB", d, 77 if d else 0)
    out += struct.pack("<I", timestamp_us) + b"\x00\x00"
    return bytes(out)


def test_decoder_reads_a_hand_made_packet_with_velodyne_angles():
    """α = 90° clockwise from forward points to the sensor's right: our −y."""
    n = 360  # one column per degree: α = 9000 is column (360 − 90) mod 360 = 270
    calib = Hdl64Calibration.evenly_spaced(2.0, -24.8, n)
    dec = Hdl64Decoder(calib, min_column_fraction=1 / n)
    # laser 0 (+2.0°) at 10 m, laser 63 (−24.8°) at 4 m
    assert dec.add_packet(_hand_packet(9000, {0: 5000, 63: 2000}, 42)) is PacketStatus.OK
    # 20.001 ms later (more than max_packet_gap_us = 20 ms): the revolution ends with what it has
    assert dec.add_packet(_hand_packet(100, {}, 42 + 20_001)) is PacketStatus.OK
    (rev,) = dec.pop_revolutions()
    assert rev.timestamp_us == 42 and rev.missing_columns == n - 1  # one column of 360 arrived
    pts = rev.points_sensor.reshape(64, n, 3)
    e0, e63 = math.radians(2.0), math.radians(-24.8)
    # laser 0: (x, y, z) = 10 · (cos 2° cos(−90°), cos 2° sin(−90°), sin 2°) = (0, −9.99391, 0.34899)
    np.testing.assert_allclose(pts[0, 270], [0.0, -10 * math.cos(e0), 10 * math.sin(e0)], atol=1e-5)
    # laser 63: 4 · (0, −cos 24.8°, −sin 24.8°) = (0, −3.63118, −1.67772)
    np.testing.assert_allclose(pts[63, 270], [0.0, -4 * math.cos(e63), 4 * math.sin(e63)], atol=1e-5)
    assert rev.intensity.reshape(64, n)[0, 270] == 77 and rev.intensity.reshape(64, n)[1, 270] == 0
    assert np.isnan(pts[1, 270]).all()  # laser 1 sent distance 0: no return
    assert np.isnan(pts[:, :270]).all() and np.isnan(pts[:, 271:]).all()  # no other column arrived


def test_azimuth_conversion_both_ways():
    # φ (ccw from +x) -> α (cw from forward): 0 -> 0, 90° (left) -> 270°, 270° (right) -> 90°, 0.5° -> 359.5°
    phi = np.deg2rad([0.0, 90.0, 270.0, 0.5])
    assert rotational_position_from_azimuth_rad(phi).tolist() == [0, 27000, 9000, 35950]
    # and back: α 9000 -> φ 270°, α 35950 -> φ 0.5°
    np.testing.assert_allclose(np.rad2deg(azimuth_rad_from_rotational_position(np.array([0, 9000, 35950]))),
                               [0.0, 270.0, 0.5], atol=1e-9)


def test_time_stamp_keeps_us_of_the_hour_and_recovers_the_hour_from_a_reference():
    hour = 3_600_000_000_000
    assert timestamp_us_of_hour(3 * hour + 999_999) == 999  # 3 h + 999.999 µs -> 999 µs past 03:00
    assert resolve_timestamp_ns(999, 3 * hour + 5_000_000_000) == 3 * hour + 999_000  # reference 5 s later
    # a stamp 1 s before the hour, read 2 s after it: the hour before the reference's
    assert resolve_timestamp_ns(3_599_000_000, 4 * hour + 2_000_000_000) == 4 * hour - 1_000_000_000
    assert resolve_timestamp_ns(10, 0) == 10_000  # never negative at the clock's start
    with pytest.raises(ValueError, match="stamp_ns must be ≥ 0"):
        timestamp_us_of_hour(-1)


def test_a_scan_after_another_carries_only_its_own_returns():
    """The packets' fixed layout (block ids, rotational positions) is made once per column count; the
    laser records are each scan's own."""
    config = LidarConfig(azimuth_steps=N)
    full = np.full((64, N), 10.0)
    first = encode_scan(hand_scan(full), config, 0)
    ranges = np.full((64, N), np.nan)
    ranges[5, 0] = 4.0  # one return: laser 5 of firing 0
    second = encode_scan(hand_scan(ranges), config, 0)
    assert first[0][4:6] == (5000).to_bytes(2, "little")  # 10 m / 2 mm in the first scan's laser 0
    p = second[0]
    assert p[4 + 5 * 3:6 + 5 * 3] == (2000).to_bytes(2, "little")  # 4 m / 2 mm
    # every other record of the second scan is empty: 3 packets × 12 blocks × 32 records, one of them set
    records = [q[100 * b + 4 + 3 * i:100 * b + 7 + 3 * i] for q in second for b in range(12) for i in range(32)]
    assert sum(r != bytes(3) for r in records) == 1 and len(records) == 3 * 12 * 32
    assert [q[0:4] for q in second] == [q[0:4] for q in first]  # the same block id and α per packet
