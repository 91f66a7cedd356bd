"""CanPacker -> CanParser round trips of every message, counters and the errors of bad input."""

import pytest

from can_dbc.e2e import crc_ok
from can_dbc.packer import CanPacker
from can_dbc.parser import CanParser, RejectReason
from can_dbc.values import GateState
from tests.can.round_trip_values import ROUND_TRIPS


@pytest.fixture
def packer(db):
    return CanPacker(db)


@pytest.fixture
def parser(db):
    return CanParser(db)


def test_every_message_has_a_round_trip_case(db):
    assert set(ROUND_TRIPS) == {m.name for m in db.messages}


@pytest.mark.parametrize("name", sorted(ROUND_TRIPS))
def test_round_trip(db, packer, parser, name):
    values, raw = ROUND_TRIPS[name]
    msg = packer.pack(name, values)
    m = db.get_message_by_name(name)
    assert msg.arbitration_id == m.frame_id and not msg.is_extended_id and msg.dlc == 8
    assert crc_ok(m.frame_id, bytes(msg.data))
    # The raw fields, read back by cantools independently of our parser.
    raw_back = m.decode(bytes(msg.data), decode_choices=False, scaling=False)
    assert {k: raw_back[k] for k in raw} == raw
    assert raw_back["COUNTER"] == 0  # first frame of this message
    decoded = parser.decode(msg)
    assert decoded.ok and decoded.reason is RejectReason.OK and decoded.name == name and decoded.counter == 0
    assert set(decoded.signals) == set(values)  # COUNTER and CRC are not payload
    for k, v in values.items():
        scale = m.get_signal_by_name(k).scale
        assert decoded.signals[k] == pytest.approx(v, abs=scale / 2 + 1e-12)  # within half a quantum


def test_little_endian_bytes_of_a_speed_command(packer):
    msg = packer.pack("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 1.234, "RIGHT_SPEED_CMD": -1.0, "ENABLE": "ACTIVE"})
    # 1234 = 0x04D2 -> d2 04; −1000 = 0xFC18 -> 18 fc; ENABLE bit 32 -> byte 4 = 01; counter 0; CRC byte 7.
    assert bytes(msg.data[:7]) == bytes([0xD2, 0x04, 0x18, 0xFC, 0x01, 0x00, 0x00])


def test_counter_rolls_15_to_0(db, packer):
    m = db.get_message_by_name("CONTROLLER_HEARTBEAT")
    values = {"GATE_STATE": 1, "FAULTS": 0, "LOOP_OVERRUNS": 0}
    counters = [m.decode(bytes(packer.pack("CONTROLLER_HEARTBEAT", values).data))["COUNTER"] for _ in range(18)]
    assert counters == list(range(16)) + [0, 1]  # +1 mod 16 per call


def test_counters_are_per_message(packer):
    hb = {"GATE_STATE": 1, "FAULTS": 0, "LOOP_OVERRUNS": 0}
    cmd = {"LEFT_SPEED_CMD": 0.0, "RIGHT_SPEED_CMD": 0.0, "ENABLE": 0}
    packer.pack("CONTROLLER_HEARTBEAT", hb)
    packer.pack("CONTROLLER_HEARTBEAT", hb)
    packer.pack("TRACK_SPEED_CMD", cmd)
    assert packer.last_counter("CONTROLLER_HEARTBEAT") == 1 and packer.last_counter("TRACK_SPEED_CMD") == 0
    assert packer.last_counter("ESTOP") is None


def test_counter_override_pairs_a_gnss_fix_and_the_roll_continues(packer, parser):
    lat = {"LATITUDE": 40.0, "ALTITUDE": 100.0}
    lon = {"LONGITUDE": -94.0, "HORIZONTAL_STD": 0.02}
    first = parser.decode(packer.pack("GNSS_LATITUDE", lat))
    paired = parser.decode(packer.pack("GNSS_LONGITUDE", lon, counter=first.counter))
    assert first.counter == paired.counter == 0
    packer.pack("GNSS_LATITUDE", lat, counter=9)
    assert parser.decode(packer.pack("GNSS_LATITUDE", lat)).counter == 10  # continues from the override


def test_timestamp(packer):
    msg = packer.pack("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": "NONE"}, timestamp_s=12.5)
    assert msg.timestamp == 12.5


@pytest.mark.parametrize(("name", "signals", "match"), [
    ("NOPE", {}, r"unknown CAN message 'NOPE'; known: .*TRACK_SPEED_CMD"),
    ("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 0.0, "RIGHT_SPEED_CMD": 0.0}, r"TRACK_SPEED_CMD: missing signal\(s\) ENABLE"),
    ("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 0.0, "RIGHT_SPEED_CMD": 0.0, "ENABLE": 0, "BRAKE": 1},
     r"TRACK_SPEED_CMD: unknown signal\(s\) BRAKE"),
    ("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 10.5, "RIGHT_SPEED_CMD": 0.0, "ENABLE": 1},
     r"TRACK_SPEED_CMD\.LEFT_SPEED_CMD = 10\.5 is outside the DBC range \[-10, 10\] m/s"),
    ("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 0.0, "RIGHT_SPEED_CMD": -10.001, "ENABLE": 1},
     r"RIGHT_SPEED_CMD = -10\.001 is outside the DBC range \[-10, 10\]"),
    ("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": float("nan"), "RIGHT_SPEED_CMD": 0.0, "ENABLE": 1},
     r"LEFT_SPEED_CMD = nan is not finite"),
    ("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": "fast", "RIGHT_SPEED_CMD": 0.0, "ENABLE": 1},
     r"LEFT_SPEED_CMD must be a number in \[-10, 10\] m/s"),
    ("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": 0.0, "RIGHT_SPEED_CMD": 0.0, "ENABLE": 2},
     r"TRACK_SPEED_CMD\.ENABLE = 2 is not one of 0 INACTIVE, 1 ACTIVE"),
    ("GNSS_STATUS", {"FIX_TYPE": 3, "SATELLITES": 5, "HDOP": 1.0}, r"GNSS_STATUS\.FIX_TYPE = 3 is not one of 0 NO_FIX"),
    ("GNSS_STATUS", {"FIX_TYPE": "RTK", "SATELLITES": 5, "HDOP": 1.0}, r"FIX_TYPE = 'RTK' is not one of"),
    ("GNSS_STATUS", {"FIX_TYPE": 1, "SATELLITES": 64, "HDOP": 1.0}, r"SATELLITES = 64 is outside the DBC range \[0, 63\]"),
    ("GNSS_STATUS", {"FIX_TYPE": 1, "SATELLITES": 7.5, "HDOP": 1.0}, r"SATELLITES = 7\.5 must be an integer"),
    ("VEHICLE_STATUS", {"DRIVE_MODE": 0, "VEHICLE_FAULTS": 256, "LEFT_SPEED_MEAS": 0.0, "RIGHT_SPEED_MEAS": 0.0},
     r"VEHICLE_FAULTS = 256 is outside the DBC range \[0, 255\]"),
    ("ESTOP", {"ESTOP_ACTIVE": 1, "ESTOP_SOURCE": 1, "COUNTER": 3}, r"ESTOP: COUNTER are filled by the packer"),
])
def test_bad_input_names_message_signal_and_range(packer, name, signals, match):
    with pytest.raises(ValueError, match=match):
        packer.pack(name, signals)


@pytest.mark.parametrize("counter", [-1, 16, 1.0, True])
def test_bad_counter_override(packer, counter):
    with pytest.raises(ValueError, match=r"ESTOP: counter must be an integer in \[0, 15\]"):
        packer.pack("ESTOP", {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0}, counter=counter)


def test_rejected_call_does_not_advance_the_counter(packer, parser):
    ok = {"ESTOP_ACTIVE": 0, "ESTOP_SOURCE": 0}
    assert parser.decode(packer.pack("ESTOP", ok)).counter == 0
    with pytest.raises(ValueError):
        packer.pack("ESTOP", {"ESTOP_ACTIVE": 2, "ESTOP_SOURCE": 0})  # 2 > max 1
    assert parser.decode(packer.pack("ESTOP", ok)).counter == 1  # still in sequence


def test_range_edges_are_accepted(db, packer):
    m = db.get_message_by_name("GNSS_LATITUDE")
    msg = packer.pack("GNSS_LATITUDE", {"LATITUDE": -90.0, "ALTITUDE": 5553.5})
    raw = m.decode(bytes(msg.data), decode_choices=False, scaling=False)
    assert raw["LATITUDE"] == -900_000_000 and raw["ALTITUDE"] == 65535  # (5553.5 + 1000) / 0.1 = uint16 max


def test_enum_members_numpy_scalars_and_choice_names_are_accepted(db, packer, parser):
    import numpy as np

    hb = packer.pack("CONTROLLER_HEARTBEAT", {"GATE_STATE": GateState.ESTOP, "FAULTS": np.uint16(3),
                                              "LOOP_OVERRUNS": np.int64(7)})
    assert parser.decode(hb).signals == {"GATE_STATE": 3, "FAULTS": 3, "LOOP_OVERRUNS": 7}
    cmd = packer.pack("TRACK_SPEED_CMD", {"LEFT_SPEED_CMD": np.float32(1.234), "RIGHT_SPEED_CMD": np.float64(-0.001),
                                          "ENABLE": "INACTIVE"})
    raw = db.get_message_by_name("TRACK_SPEED_CMD").decode(bytes(cmd.data), decode_choices=False, scaling=False)
    # float32(1.234) = 1.23399996… -> round(1233.99996) = 1234; −0.001 -> −1; INACTIVE -> 0.
    assert (raw["LEFT_SPEED_CMD"], raw["RIGHT_SPEED_CMD"], raw["ENABLE"]) == (1234, -1, 0)
