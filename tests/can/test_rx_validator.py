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


def test_a_repeated_frame_is_rejected_and_counted(rx, packer):
    first = status(packer, counter=4)
    assert rx.accept(first, 0).ok
    r = rx.accept(first, 20 * MS)  # the same frame again: a duplicate, or a sender stuck on it
    assert (r.ok, r.reason, r.signals, r.counter) == (False, RxReason.REPEATED_COUNTER, {}, 4)
    assert rx.rejections[("VEHICLE_STATUS", "REPEATED_COUNTER")] == 1
    assert rx.integrity_faults() == {}  # one duplicate is no second sender


def test_the_same_counter_with_other_bytes_is_a_second_sender_latched_until_cleared(rx, packer):
    assert rx.accept(status(packer, counter=4), 0).ok
    r = rx.accept(status(packer, counter=4, left=2.0), 20 * MS)
    assert (r.ok, r.reason, r.counter) == (False, RxReason.TWO_SENDERS, 4)
    assert rx.latest("VEHICLE_STATUS")[0]["LEFT_SPEED_MEAS"] == pytest.approx(1.5)  # the 2.0 never got in
    assert rx.integrity_faults() == {"VEHICLE_STATUS": "VEHICLE_STATUS: counter 4 with other bytes than the last "
                                     "frame's — a second sender on its id, or the sender restarted"}
    assert rx.accept(status(packer, counter=5), 40 * MS).ok  # in sequence again: accepted, the fault stays
    assert "VEHICLE_STATUS" in rx.integrity_faults()
    rx.clear_integrity()  # an operator's e-stop reset
    assert rx.integrity_faults() == {}


def test_lost_frames_cost_themselves_alone(rx, packer):
    assert rx.accept(status(packer, counter=4), 0).ok
    r = rx.accept(status(packer, counter=6, left=2.0), 40 * MS)  # 5 was lost: step 2 ≤ max_delta 3
    assert r.ok and r.signals["LEFT_SPEED_MEAS"] == pytest.approx(2.0)
    assert rx.accept(status(packer, counter=9, left=3.0), 100 * MS).ok  # 7 and 8 lost: step 3
    assert rx.lost_frames["VEHICLE_STATUS"] == 1 + 2 and sum(rx.rejections.values()) == 0


def test_a_skip_beyond_max_delta_is_rejected_and_the_stream_resyncs(rx, packer):
    assert rx.accept(status(packer, counter=4), 0).ok
    # step 4 > 3 one cycle later: a sender skipping counters (4 lost frames would have taken 80 ms, beyond the
    # 60 ms timeout, after which the stream starts again — see below)
    r = rx.accept(status(packer, counter=8, left=2.0), 20 * MS)
    assert (r.ok, r.reason) == (False, RxReason.SKIPPED_COUNTER)
    r = rx.accept(status(packer, counter=9, left=3.0), 40 * MS)  # 8 + 1: in sequence with the rejected one
    assert r.ok and r.signals["LEFT_SPEED_MEAS"] == pytest.approx(3.0)
    assert rx.rejections[("VEHICLE_STATUS", "SKIPPED_COUNTER")] == 1 and rx.accepted["VEHICLE_STATUS"] == 2


def test_after_a_silence_beyond_the_timeout_the_stream_starts_again(rx, packer):
    assert rx.accept(status(packer, counter=7), 0).ok
    # 61 ms later (timeout 60 ms): the counter may have wrapped any number of times; 6 is no second sender
    assert rx.accept(status(packer, counter=6), 61 * MS).ok
    assert rx.integrity_faults() == {} and sum(rx.rejections.values()) == 0
    assert rx.accept(status(packer, counter=6, left=2.0), 81 * MS).reason is RxReason.TWO_SENDERS  # 20 ms on: judged


def test_a_counter_going_back_is_a_second_sender(rx, packer):
    assert rx.accept(status(packer, counter=5), 0).ok
    r = rx.accept(status(packer, counter=4), 1 * MS)  # step (4 − 5) mod 16 = 15: one behind
    assert r.reason is RxReason.TWO_SENDERS
    assert rx.integrity_faults()["VEHICLE_STATUS"].startswith("VEHICLE_STATUS: counter went back from 5 to 4")


def test_a_sustained_rejection_rate_is_a_fault_while_it_lasts(rx, packer):
    now = 0
    for i in range(50):  # every 4th frame corrupt: 12 or 13 of 50 ≥ 10
        frame = status(packer)
        if i % 4 == 0:
            frame.data[0] ^= 0x01
        rx.accept(frame, now)
        now += 20 * MS
    assert rx.integrity_faults()["VEHICLE_STATUS"] == "VEHICLE_STATUS: 13 of its last 50 frames rejected"
    for _ in range(50):  # 50 clean frames push them out of the window
        rx.accept(status(packer), now)
        now += 20 * MS
    assert rx.integrity_faults() == {}


def test_bad_crc_is_rejected_counted_and_not_latest(rx, packer):
    assert rx.accept(status(packer), 0).ok
    bad = status(packer, left=2.0)
    bad.data[0] ^= 0x01
    r = rx.accept(bad, 20 * MS)
    assert (r.ok, r.name, r.reason, r.signals) == (False, "VEHICLE_STATUS", RxReason.BAD_CRC, {})
    assert rx.rejections[("VEHICLE_STATUS", "BAD_CRC")] == 1
    assert rx.latest("VEHICLE_STATUS") == ({"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0, "LEFT_SPEED_MEAS": pytest.approx(1.5),
                                            "RIGHT_SPEED_MEAS": pytest.approx(-1.5)}, 0)
    # The corrupt frame did not move the counter: the next packed frame (counter 2) is 0 -> 2, one frame lost
    assert rx.accept(status(packer), 40 * MS).ok and rx.lost_frames["VEHICLE_STATUS"] == 1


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
        assert rx.accept(status(packer, counter=0), i * 20 * MS).reason is RxReason.REPEATED_COUNTER  # same bytes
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
