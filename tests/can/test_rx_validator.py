"""RxValidator: counter sequence, resynchronisation, freshness and the rejection counts."""

import can
import pytest

from can_dbc.packer import CanPacker
from vehicle.can_io.rx_validator import MAX_UNKNOWN_ID_KEYS, OTHER_UNKNOWN_ID_KEY, RxReason, RxValidator

MS = 1_000_000
STATUS = {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0, "LEFT_SPEED_MEAS": 1.5, "RIGHT_SPEED_MEAS": -1.5}
VEHICLE_MESSAGES = ("ESTOP", "VEHICLE_STATUS", "IMU_RATES", "IMU_ACCEL", "ATTITUDE", "GNSS_LATITUDE",
                    "GNSS_LONGITUDE", "GNSS_STATUS", "GNSS_VELOCITY")


@pytest.fixture
def rx(db):
    return RxValidator(db, VEHICLE_MESSAGES)


@pytest.fixture
def packer(db):
    return CanPacker(db)


def status(packer, counter=None, left=1.5):
    return packer.pack("VEHICLE_STATUS", dict(STATUS, LEFT_SPEED_MEAS=left), counter=counter)


def test_in_sequence_frames_are_accepted_through_the_rollover(rx, packer):
    results = [rx.accept(status(packer), now_ns=i * 20 * MS) for i in range(20)]  # counters 0..15, 0..3
    assert all(r.ok and r.reason is RxReason.OK for r in results)
    assert [r.counter for r in results] == list(range(16)) + [0, 1, 2, 3]
    assert rx.accepted["VEHICLE_STATUS"] == 20 and sum(rx.rejections.values()) == 0


def test_repeated_counter_is_rejected_and_counted(rx, packer):
    assert rx.accept(status(packer, counter=4), 0).ok
    r = rx.accept(status(packer, counter=4, left=2.0), 20 * MS)
    assert (r.ok, r.reason, r.signals, r.counter) == (False, RxReason.REPEATED_COUNTER, {}, 4)
    assert rx.rejections[("VEHICLE_STATUS", "REPEATED_COUNTER")] == 1
    assert rx.latest("VEHICLE_STATUS")[0]["LEFT_SPEED_MEAS"] == pytest.approx(1.5)  # the stuck frame's 2.0 never got in


def test_skipped_counter_is_rejected_and_the_stream_resyncs(rx, packer):
    assert rx.accept(status(packer, counter=4), 0).ok
    r = rx.accept(status(packer, counter=6, left=2.0), 40 * MS)  # 5 was lost
    assert (r.ok, r.reason) == (False, RxReason.SKIPPED_COUNTER)
    r = rx.accept(status(packer, counter=7, left=3.0), 60 * MS)  # 6 + 1: in sequence with the rejected one
    assert r.ok and r.signals["LEFT_SPEED_MEAS"] == pytest.approx(3.0)
    assert rx.rejections[("VEHICLE_STATUS", "SKIPPED_COUNTER")] == 1 and rx.accepted["VEHICLE_STATUS"] == 2


def test_out_of_order_frame_is_rejected(rx, packer):
    assert rx.accept(status(packer, counter=5), 0).ok
    assert rx.accept(status(packer, counter=4), 1 * MS).reason is RxReason.SKIPPED_COUNTER  # step (4 − 5) mod 16 = 15


def test_bad_crc_is_rejected_counted_and_not_latest(rx, packer):
    assert rx.accept(status(packer), 0).ok
    bad = status(packer, left=2.0)
    bad.data[0] ^= 0x01
    r = rx.accept(bad, 20 * MS)
    assert (r.ok, r.name, r.reason, r.signals) == (False, "VEHICLE_STATUS", RxReason.BAD_CRC, {})
    assert rx.rejections[("VEHICLE_STATUS", "BAD_CRC")] == 1
    assert rx.latest("VEHICLE_STATUS") == ({"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0, "LEFT_SPEED_MEAS": pytest.approx(1.5),
                                            "RIGHT_SPEED_MEAS": pytest.approx(-1.5)}, 0)
    # The corrupt frame did not move the counter: the next packed frame (counter 2) is a skip of 0 -> 2 ...
    assert rx.accept(status(packer), 40 * MS).reason is RxReason.SKIPPED_COUNTER
    # ... and the one after (3) is in sequence again.
    assert rx.accept(status(packer), 60 * MS).ok


def test_timeout_after_three_cycles(rx, packer):
    # VEHICLE_STATUS cycle 20 ms × 3 = 60 ms.
    assert rx.timeout_ns["VEHICLE_STATUS"] == 60 * MS
    assert not rx.is_fresh("VEHICLE_STATUS", 0)  # nothing received yet
    rx.accept(status(packer), now_ns=1000 * MS)
    assert rx.is_fresh("VEHICLE_STATUS", 1000 * MS)
    assert rx.is_fresh("VEHICLE_STATUS", 1060 * MS)  # exactly 60 ms old: still fresh
    assert not rx.is_fresh("VEHICLE_STATUS", 1060 * MS + 1)  # 1 ns later: stale
    assert rx.age_ns("VEHICLE_STATUS", 1070 * MS) == 70 * MS
    assert not rx.is_fresh("VEHICLE_STATUS", 999 * MS)  # an rx time in the future is not fresh


def test_timeouts_follow_each_cycle_time(db):
    rx = RxValidator(db, ["IMU_RATES", "GNSS_STATUS", "ESTOP"], timeout_cycles=5)
    assert rx.timeout_ns == {"IMU_RATES": 50 * MS, "GNSS_STATUS": 500 * MS, "ESTOP": 250 * MS}  # 5 × 10, 100, 50 ms


def test_rejected_frames_do_not_refresh(rx, packer):
    rx.accept(status(packer, counter=0), 0)
    for i in range(1, 5):  # a stuck sender repeating counter 0 every 20 ms
        assert rx.accept(status(packer, counter=0), i * 20 * MS).reason is RxReason.REPEATED_COUNTER
    assert not rx.is_fresh("VEHICLE_STATUS", 80 * MS)  # last valid frame at 0: 80 ms > 60 ms


def test_not_expected_message(rx, packer):
    cmd = packer.pack("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 0.0, "RIGHT_SPEED_CMD": 0.0, "ENABLE": 0})
    r = rx.accept(cmd, 0)
    assert (r.ok, r.name, r.reason) == (False, "TRACK_SPEED_CMD", RxReason.NOT_EXPECTED)
    assert rx.rejections[("TRACK_SPEED_CMD", "NOT_EXPECTED")] == 1


def test_unknown_ids_are_keyed_by_hex_and_bounded(rx):
    r = rx.accept(can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False), 0)
    assert (r.ok, r.name, r.reason) == (False, None, RxReason.UNKNOWN_ID)
    assert rx.rejections[("0x7FF", "UNKNOWN_ID")] == 1
    rx.accept(can.Message(arbitration_id=0x200, data=bytes(8), is_extended_id=True), 0)
    assert rx.rejections[("0x00000200x", "UNKNOWN_ID")] == 1
    for i in range(1000):  # a flood of distinct extended ids
        rx.accept(can.Message(arbitration_id=0x10000 + i, data=bytes(8), is_extended_id=True), 0)
    unknown_keys = {k for k, reason in rx.rejections if reason == "UNKNOWN_ID"}
    assert len(unknown_keys) == MAX_UNKNOWN_ID_KEYS + 1  # 256 distinct + the shared "other" key
    # 1002 unknown frames in all; the first 256 distinct ids have their own key, the other 746 share one.
    assert rx.rejections[(OTHER_UNKNOWN_ID_KEY, "UNKNOWN_ID")] == 1002 - MAX_UNKNOWN_ID_KEYS


def test_bad_length_is_counted_under_the_name(rx):
    rx.accept(can.Message(arbitration_id=0x210, data=bytes(4), is_extended_id=False), 0)
    assert rx.rejections[("IMU_RATES", "BAD_LENGTH")] == 1


def test_streams_are_independent(rx, packer):
    rates = {"GYRO_X": 0.0, "GYRO_Y": 0.0, "GYRO_Z": 0.01}
    assert rx.accept(status(packer, counter=3), 0).ok
    assert rx.accept(packer.pack("IMU_RATES", rates, counter=3), 0).ok  # same counter, other message: fine
    assert rx.accept(status(packer, counter=4), MS).ok


def test_gnss_pair_shares_a_counter(rx, packer):
    lat = rx.accept(packer.pack("GNSS_LATITUDE", {"LATITUDE": 40.05, "ALTITUDE": 250.0}, counter=7), 0)
    lon = rx.accept(packer.pack("GNSS_LONGITUDE", {"LONGITUDE": -94.6, "HORIZONTAL_STD": 0.03}, counter=7), 0)
    assert lat.ok and lon.ok and lat.counter == lon.counter == 7


def test_queries_of_names_not_validated_raise(rx):
    with pytest.raises(KeyError, match="'TRACK_SPEED_CMD' is not validated here"):
        rx.latest("TRACK_SPEED_CMD")
    assert rx.latest("ESTOP") is None


@pytest.mark.parametrize(("names", "cycles", "match"), [
    (["NOPE"], 3, r"unknown CAN message\(s\) NOPE"),
    ([], 3, "at least one"),
    (["ESTOP"], 0, "timeout_cycles must be an integer >= 1"),
])
def test_bad_construction(db, names, cycles, match):
    with pytest.raises(ValueError, match=match):
        RxValidator(db, names, timeout_cycles=cycles)


def test_seeded_random_corruption_never_returns_ok(db, rx, packer):
    """Over 2000 seeded single-bit flips of good frames, nothing corrupt is accepted."""
    import random

    rng = random.Random(1234)
    accepted_corrupt = 0
    for i in range(2000):
        msg = status(packer)
        bit = rng.randrange(64)
        msg.data[bit // 8] ^= 1 << (bit % 8)
        accepted_corrupt += rx.accept(msg, i * MS).ok
    assert accepted_corrupt == 0  # CRC-8 detects every single-bit error
    assert rx.rejections[("VEHICLE_STATUS", "BAD_CRC")] == 2000


def test_every_parser_reason_has_an_rx_reason():
    from can_dbc.parser import RejectReason

    assert {r.name for r in RejectReason} <= {r.name for r in RxReason}
