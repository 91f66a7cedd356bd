"""Well-formed packets of random content (vehicle/pointcloud/packet_plausibility.py): rejected before decoding and
counted by cause; the genuine packets around them give the revolution bit for bit; and no packet of the
simulator's encoded revolutions is ever rejected, for the HDL-64E, VLP-16 and VLP-32C in each return mode."""

from __future__ import annotations

import struct
from collections import Counter

import numpy as np
import pytest

from sim_bridge.lidar_packets import encode_calibrated
from sim_bridge.lidar_packets.calibrated import angles_only
from vehicle.pointcloud.hdl64_packet import BLOCK_SIZE, TIMESTAMP_OFFSET
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.packet_plausibility import REANCHOR_PACKETS, TimestampCheck, max_firing_step
from vehicle.pointcloud.velodyne_stream import PRODUCT_ID, RETURN_MODE_BYTE, VelodyneStreamDecoder

STEPS = 240  # 1.5° columns: whole packets for every model and return mode (24 firings a VLP-16 packet at most)
PERIOD_US = 100_000  # 10 Hz
HOUR_US = 3_600_000_000
MODES = [("hdl64e", "strongest"), ("hdl64e", "last"), ("vlp16", "strongest"), ("vlp16", "last"), ("vlp16", "dual"),
         ("vlp32c", "strongest"), ("vlp32c", "last"), ("vlp32c", "dual")]


def _calibration(model: str) -> LaserCalibration:
    """The bundled calibration, its angles only (what the simulator encodes)."""
    return angles_only(LaserCalibration.bundled(model))


def _revolutions(model: str, mode: str, count: int, seed: int, steps: int = STEPS) -> list[list[bytes]]:
    """``count`` consecutive encoded revolutions (10 Hz) of seeded ranges 2–80 m, a tenth without return."""
    cal = _calibration(model)
    rng = np.random.default_rng(seed)
    out = []
    for r in range(count):
        ranges = rng.uniform(2.0, 80.0, (cal.n_lasers, steps))
        ranges[rng.random(ranges.shape) < 0.1] = np.nan
        last = ranges + rng.uniform(3.0, 10.0, ranges.shape) if mode == "dual" else None
        out.append(encode_calibrated(ranges, cal, 7_000_000_000 + r * PERIOD_US * 1000, return_mode=mode,
                                     last_ranges_m=last))
    return out


def _decoder(model: str, mode: str, steps: int = STEPS) -> VelodyneStreamDecoder:
    return VelodyneStreamDecoder(_calibration(model), steps, mode)


@pytest.mark.parametrize(("model", "mode"), MODES)
@pytest.mark.parametrize("steps", [STEPS, 1200])
def test_no_genuine_packet_is_ever_rejected(model, mode, steps):
    decoder = _decoder(model, mode, steps)
    revolutions = _revolutions(model, mode, 3, seed=11, steps=steps)
    for packets in revolutions:
        for p in packets:
            decoder.add_packet(p)
    c = decoder.counters
    # every packet of three revolutions taken: none malformed, none implausible; each revolution delivered whole
    # at its last packet (every column filled)
    assert c.packets == sum(map(len, revolutions)) and c.malformed == 0, c
    assert c.azimuth_sequence == c.timestamp_back == c.timestamp_jump == 0
    assert c.revolutions == 3 and c.incomplete == c.dropped == 0


def _implausible(kind: str, model: str, mode: str, rng: np.random.Generator, genuine: bytes, last_us: int) -> bytes:
    """A packet of the right length and block ids (and, unless the kind is about them, factory bytes) whose content
    is wrong as ``kind`` says; ``last_us``: the genuine stream's last time stamp."""
    b = bytearray(genuine)
    if kind in ("random azimuths", "azimuth out of range"):
        beyond = int(rng.integers(12)) if kind == "azimuth out of range" else -1  # the block at 360° or more
        for block in range(12):  # every block's position and all its 32 returns random
            at = block * BLOCK_SIZE
            b[at + 4:at + BLOCK_SIZE] = rng.bytes(BLOCK_SIZE - 4)
            low, high = (36000, 65536) if block == beyond else (0, 36000)
            struct.pack_into("<H", b, at + 2, int(rng.integers(low, high)))
    elif kind == "another model's product id":
        b[1205] = PRODUCT_ID["vlp32c" if model == "vlp16" else "vlp16"]
    elif kind == "a return mode it cannot give":
        b[1204] = RETURN_MODE_BYTE["strongest" if mode != "strongest" else "last"]
    elif kind == "an unknown return-mode byte":
        b[1204] = int(rng.choice([0x00, 0x36, 0x3A, 0xFF]))
    elif kind == "time stamp back":  # 1 ms … 10 min before the stream's last (µs of the hour: modulo an hour)
        struct.pack_into("<I", b, TIMESTAMP_OFFSET, (last_us - int(rng.integers(1_000, 600_000_000))) % HOUR_US)
    elif kind == "time stamp jump":  # 1.001 s … 29 min after it
        struct.pack_into("<I", b, TIMESTAMP_OFFSET, (last_us + int(rng.integers(1_001_000, 1_740_000_000))) % HOUR_US)
    else:
        raise ValueError(kind)
    return bytes(b)


CAUSE = {"random azimuths": "azimuth_sequence", "azimuth out of range": "bad_azimuth",
         "another model's product id": "wrong_model", "a return mode it cannot give": "wrong_return_mode",
         "an unknown return-mode byte": "bad_factory", "time stamp back": "timestamp_back",
         "time stamp jump": "timestamp_jump"}


def _kinds(model: str, mode: str) -> list[str]:
    kinds = ["random azimuths", "azimuth out of range", "time stamp back", "time stamp jump"]
    if model != "hdl64e":  # the HDL-64E's last two bytes are its rotating status, not factory bytes
        kinds += ["another model's product id", "an unknown return-mode byte"]
        if mode != "dual":  # a dual stream takes any single-return packet of... none: dual packets give every mode
            kinds.append("a return mode it cannot give")
    return kinds


@pytest.mark.parametrize(("model", "mode"), MODES)
def test_random_content_is_rejected_by_cause_and_the_revolution_is_the_clean_one(model, mode):
    rng = np.random.default_rng(20261224)
    revolutions = _revolutions(model, mode, 2, seed=5)
    clean = _decoder(model, mode)
    for packets in revolutions:
        for p in packets:
            clean.add_packet(p)
    want = clean.pop_revolutions()[0]

    decoder, sent = _decoder(model, mode), Counter()
    kinds = _kinds(model, mode)
    first = revolutions[0]
    last_us = struct.unpack_from("<I", first[0], TIMESTAMP_OFFSET)[0]
    for k, p in enumerate(first + revolutions[1]):
        if k in (1, len(first) // 2, len(first) - 1):  # after the first packet, mid-turn, before the last
            for _ in range(40):
                kind = kinds[int(rng.integers(len(kinds)))]
                decoder.add_packet(_implausible(kind, model, mode, rng, first[k], last_us))
                sent[CAUSE[kind]] += 1
        decoder.add_packet(p)
    c = decoder.counters
    # every one of the 120 rejected, each counted under its cause, and nothing else rejected
    assert c.malformed == sum(sent.values()) == 120
    assert {cause: getattr(c, cause) for cause in sent} == dict(sent), (dict(sent), c)
    got = decoder.pop_revolutions()[0]
    assert got.timestamp_us == want.timestamp_us and got.missing_columns == want.missing_columns == 0
    np.testing.assert_array_equal(got.points_sensor, want.points_sensor)  # bit for bit, NaN where NaN
    np.testing.assert_array_equal(got.intensity, want.intensity)
    np.testing.assert_array_equal(got.ring, want.ring)


def test_the_firing_step_bound_is_twice_the_nominal_step_and_rounding():
    assert max_firing_step(240) == 2 * 150 + 2  # 36000 / 240 = 150 units a firing
    assert max_firing_step(1024) == 2 * 36 + 2  # ⌈35.16⌉ = 36


def test_a_sensor_that_paused_beyond_the_bound_costs_three_packets():
    check = TimestampCheck(max_jump_us=1_000_000)
    assert check.check(1_000) is None
    after = [check.check(5_000_000 + 300 * k) for k in range(6)]  # 5 s later, 300 µs apart
    # the first REANCHOR_PACKETS − 1 = 3 rejected as a jump, the fourth starts the new timeline, the rest follow it
    assert after == ["time stamp jumped ahead"] * (REANCHOR_PACKETS - 1) + [None, None, None]
    assert check.check(5_000_000 - 1) == "time stamp went back"  # before the new timeline's last (5,001,500)
    # the hour's wrap is not a step back: 3,599,999,900 µs then 100 µs is 200 µs later
    wrap = TimestampCheck()
    assert wrap.check(3_599_999_900) is None and wrap.check(100) is None
