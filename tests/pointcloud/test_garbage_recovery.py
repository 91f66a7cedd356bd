"""After a burst of malformed datagrams the first valid packet is used: the revolution completes on the valid
packets exactly as if the burst had never come, and the burst is counted, datagram by datagram, by reason.

The burst goes just before the packet that completes a revolution, so that packet's being used is visible:
1024 columns, 6 firings a packet -> 171 packets, the last carrying firings 1020–1023 (its last two are
padding). Without it the revolution has 1020 of 1024 columns, is not complete, and nothing is delivered
before the next revolution's wrap: a frame right after it proves it counted. Elsewhere (before the first
packet, mid-turn) the revolution's being bit-for-bit the clean one shows it, each packet carrying columns
no other does. Every burst is seeded.
"""

import socket
import struct
import time

import numpy as np
import pytest

from sim_bridge.lidar_packets import encode_calibrated, encode_scan
from tests.pointcloud.conftest import calibration_of
from vehicle.pointcloud.hdl64_decoder import Hdl64Decoder, PacketStatus
from vehicle.pointcloud.hdl64_packet import BLOCK_SIZE, LOWER_BLOCK_ID, PACKET_SIZE, TIMESTAMP_OFFSET, UPPER_BLOCK_ID
from vehicle.pointcloud.laser_calibration import LaserCalibration
from vehicle.pointcloud.udp_source import UdpPointCloudSource
from vehicle.pointcloud.velodyne_stream import VelodyneStreamDecoder

PERIOD_NS = 100_000_000  # 10 Hz
KINDS = ("wrong_size", "random", "block_id", "azimuth", "timestamp", "truncated")
REASON = {"wrong_size": "wrong_size", "truncated": "wrong_size", "random": "bad_block_id",
          "block_id": "bad_block_id", "azimuth": "bad_azimuth", "timestamp": "bad_timestamp"}


def malformed(kind: str, rng: np.random.Generator, valid: bytes) -> bytes:
    """One datagram the decoder must reject as ``REASON[kind]``; ``valid`` is a packet of the stream it
    imitates (an HDL-64E's block ids alternate upper / lower, a VLP's are all upper)."""
    if kind == "wrong_size":  # 0 … 2000 bytes, never 1206
        size = int(rng.integers(0, 2000))
        return rng.bytes(size if size < PACKET_SIZE else size + 1)
    if kind == "random":  # 1206 random bytes: twelve random block ids match by chance with p = 2^-192
        return rng.bytes(PACKET_SIZE)
    if kind == "truncated":  # the stream's own packet cut short
        return valid[:int(rng.integers(1, PACKET_SIZE))]
    b = bytearray(valid)
    block = int(rng.integers(0, 12))
    if kind == "block_id":  # one block's id: the other half's (0xEEFF <-> 0xDDFF) or anything else
        current = struct.unpack_from("<H", b, block * BLOCK_SIZE)[0]
        wrong = LOWER_BLOCK_ID if current == UPPER_BLOCK_ID else UPPER_BLOCK_ID
        if rng.random() < 0.5:
            wrong = int(rng.choice([0x0000, 0xFFFF, 0xEEEE, 0xCCFF, 0xFFEE]))
        struct.pack_into("<H", b, block * BLOCK_SIZE, wrong)
    elif kind == "azimuth":  # a rotational position in [360.00°, 655.35°]
        struct.pack_into("<H", b, block * BLOCK_SIZE + 2, int(rng.integers(36000, 65536)))
    elif kind == "timestamp":  # one hour of µs or more
        struct.pack_into("<I", b, TIMESTAMP_OFFSET, int(rng.integers(3_600_000_000, 2 ** 32)))
    else:
        raise ValueError(kind)
    return bytes(b)


def burst(kinds, n: int, seed: int, valid: bytes) -> tuple[list[bytes], dict[str, int]]:
    """``n`` malformed datagrams of ``kinds`` in seeded random order, and how many of each reason."""
    rng = np.random.default_rng(seed)
    picks = [kinds[int(i)] for i in rng.integers(0, len(kinds), n)]
    counts = {reason: 0 for reason in REASON.values()}
    for kind in picks:
        counts[REASON[kind]] += 1
    return [malformed(kind, rng, valid) for kind in picks], counts


@pytest.fixture(scope="module")
def two_revolutions(ramp_scans):
    cfg, scan = ramp_scans[1024]
    first = encode_scan(scan, cfg, scan.stamp_ns)
    second = encode_scan(scan, cfg, scan.stamp_ns + PERIOD_NS)
    assert len(first) == len(second) == 171
    return cfg, scan, first, second


def _clean(cfg, packets):
    dec = Hdl64Decoder(calibration_of(cfg))
    for p in packets:
        assert dec.add_packet(p) is PacketStatus.OK
    return dec.pop_revolutions(), dec.counters


@pytest.mark.parametrize("kind", KINDS + ("all",))
@pytest.mark.parametrize("n", [1, 500])
@pytest.mark.parametrize("at", [0, 85, 170])  # before the first packet, mid-turn, before the last
def test_the_first_valid_packet_after_a_burst_is_used(two_revolutions, kind, n, at):
    cfg, scan, first, second = two_revolutions
    (want,), clean = _clean(cfg, first)
    kinds = KINDS if kind == "all" else (kind,)
    junk, counts = burst(kinds, n, seed=1000 * at + n, valid=first[at])
    dec = Hdl64Decoder(calibration_of(cfg))
    for p in first[:at]:
        dec.add_packet(p)
    for p in junk:
        assert dec.add_packet(p) is not PacketStatus.OK
    assert dec.pop_revolutions() == []
    assert dec.add_packet(first[at]) is PacketStatus.OK  # the first valid packet after the burst is taken …
    for p in first[at + 1:]:
        dec.add_packet(p)
    (got,) = dec.pop_revolutions()  # … and the revolution completes on packet 170 (columns 1020–1023)
    assert got.complete and got.timestamp_us == want.timestamp_us
    np.testing.assert_array_equal(got.points_sensor, want.points_sensor)
    np.testing.assert_array_equal(got.intensity, want.intensity)
    c = dec.counters
    assert (c.packets, c.malformed) == (171 + n, n)
    assert {reason: getattr(c, reason) for reason in counts} == counts
    assert (c.revolutions, c.incomplete, c.dropped, c.late_firings) == (1, 0, 0, 0) == (
        clean.revolutions, clean.incomplete, clean.dropped, clean.late_firings)
    for p in second:  # and the next revolution is as it would have been
        dec.add_packet(p)
    (nxt,) = dec.pop_revolutions()
    assert nxt.complete and nxt.timestamp_us - got.timestamp_us == 100_000  # 100 ms later, in µs


def test_a_burst_between_two_revolutions_leaves_both_whole(two_revolutions):
    """The burst after a completed revolution (the decoder waiting for the azimuth to wrap) and before the
    next one's first packet: neither the wait nor the next revolution's start is moved."""
    cfg, scan, first, second = two_revolutions
    (a_clean,), _ = _clean(cfg, first)
    (b_clean,), _ = _clean(cfg, second)
    junk, counts = burst(KINDS, 1000, seed=7, valid=second[0])
    dec = Hdl64Decoder(calibration_of(cfg))
    revs = []
    for p in first + junk + second:
        dec.add_packet(p)
        revs += dec.pop_revolutions()
    assert [r.complete for r in revs] == [True, True]
    np.testing.assert_array_equal(revs[0].points_sensor, a_clean.points_sensor)
    np.testing.assert_array_equal(revs[1].points_sensor, b_clean.points_sensor)
    c = dec.counters
    assert (c.packets, c.malformed, c.revolutions, c.dropped, c.late_firings) == (2 * 171 + 1000, 1000, 2, 0, 0)
    assert {reason: getattr(c, reason) for reason in counts} == counts


@pytest.mark.parametrize("model, lasers", [("vlp16", 16), ("vlp32c", 32)])
def test_a_vlp_stream_uses_the_first_valid_packet_after_a_burst(model, lasers):
    """The same for velodyne-decoder's path: 240 columns, 24 (VLP-16) / 12 (VLP-32C) firings a packet ->
    10 / 20 packets; the burst before the last one."""
    cal = LaserCalibration.bundled(model)
    ranges = np.random.default_rng(5).uniform(3.0, 50.0, (lasers, 240))
    packets = encode_calibrated(ranges, cal, 3_600_000_000_000 + 250_000_000)
    clean = VelodyneStreamDecoder(cal, 240)
    for p in packets:
        clean.add_packet(p)
    (want,) = clean.pop_revolutions()
    junk, counts = burst(KINDS, 500, seed=11, valid=packets[-1])
    dec = VelodyneStreamDecoder(cal, 240)
    for p in packets[:-1] + junk:
        dec.add_packet(p)
    assert dec.pop_revolutions() == []
    assert dec.add_packet(packets[-1]) is PacketStatus.OK
    (got,) = dec.pop_revolutions()
    assert got.complete
    np.testing.assert_array_equal(got.points_sensor, want.points_sensor)
    c = dec.counters
    assert (c.packets, c.malformed, c.revolutions, c.dropped) == (len(packets) + 500, 500, 1, 0)
    assert {reason: getattr(c, reason) for reason in counts} == counts


def _wait(predicate, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.001)
    return False


def test_udp_a_burst_on_the_socket_costs_no_valid_packet(two_revolutions):
    """On a real socket (127.0.0.1): revolution 1 but its last packet, a burst of 2,000 malformed datagrams,
    then that last packet — its frame must come at once — then revolution 2. The burst is sent in slices of
    64, each read before the next goes: a kernel buffer at Linux's default net.core.rmem_max (416 kB of
    accounting, ~2.3 kB per 1206-byte datagram on loopback) holds ~180, and datagrams the kernel drops
    for a full buffer never reach any receiver; the last slice and the valid packet go back to back."""
    cfg, scan, first, second = two_revolutions
    (want,), _ = _clean(cfg, first)
    junk, counts = burst(KINDS, 2000, seed=3, valid=first[170])
    with UdpPointCloudSource(0, calibration=calibration_of(cfg)) as source, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        address = ("127.0.0.1", source.port)

        def send(datagrams, then_wait=True):
            before = source.stats.packets
            for d in datagrams:
                tx.sendto(d, address)
            if then_wait:
                assert _wait(lambda: source.stats.packets == before + len(datagrams))

        for start in range(0, 170, 64):
            send(first[start:min(start + 64, 170)])
        slices = [junk[i:i + 64] for i in range(0, len(junk), 64)]
        for s in slices[:-1]:
            send(s)
        send(slices[-1] + [first[170]], then_wait=False)
        assert _wait(lambda: source.stats.frames == 1)  # packet 170, right after 2,000 rejects, completed it
        frame = source.poll(scan.stamp_ns)
        assert frame.complete
        np.testing.assert_array_equal(frame.points_sensor, want.points_sensor)
        for start in range(0, 171, 64):
            send(second[start:start + 64])
        assert _wait(lambda: source.stats.frames == 2)
        assert source.poll(scan.stamp_ns).complete
        s = source.stats
        assert (s.packets, s.malformed_packets, s.frames, s.incomplete_frames, s.dropped_frames) == (
            2 * 171 + 2000, 2000, 2, 0, 0)
        c = source.decoder_counters
        assert {reason: getattr(c, reason) for reason in counts} == counts
