"""CanParser: every way a frame can be wrong is a result, never an exception."""

import can
import pytest

from can_dbc.e2e import frame_crc
from can_dbc.packer import CanPacker
from can_dbc.parser import CanParser, RejectReason

STATUS = {"DRIVE_MODE": 1, "VEHICLE_FAULTS": 0, "LEFT_SPEED_MEAS": 1.0, "RIGHT_SPEED_MEAS": 1.0}


@pytest.fixture
def parser(db):
    return CanParser(db)


def frame(arbitration_id: int, payload7: bytes, **kwargs) -> can.Message:
    """A frame with a correct CRC over ``payload7`` (bytes 0–6)."""
    data = bytes(payload7) + bytes([frame_crc(arbitration_id, bytes(payload7) + b"\0")])
    return can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=False, **kwargs)


def test_unknown_id(parser):
    r = parser.decode(frame(0x123, bytes(7)))
    assert (r.ok, r.name, r.reason, r.signals, r.counter) == (False, None, RejectReason.UNKNOWN_ID, {}, None)


def test_extended_id_with_a_known_number_is_unknown(parser):
    good = frame(0x200, bytes(7))
    ext = can.Message(arbitration_id=0x200, data=good.data, is_extended_id=True)
    assert parser.decode(ext).reason is RejectReason.UNKNOWN_ID  # 29-bit 0x200 is not our 11-bit 0x200


def test_error_frame_is_unknown(parser):
    err = can.Message(arbitration_id=0x200, data=bytes(8), is_extended_id=False, is_error_frame=True)
    assert parser.decode(err).reason is RejectReason.UNKNOWN_ID


@pytest.mark.parametrize("length", [0, 7])
def test_short_frame(db, parser, length):
    good = CanPacker(db).pack("VEHICLE_STATUS", STATUS)
    short = can.Message(arbitration_id=0x200, data=bytes(good.data[:length]), is_extended_id=False)
    r = parser.decode(short)
    assert (r.ok, r.name, r.reason) == (False, "VEHICLE_STATUS", RejectReason.BAD_LENGTH)


def test_remote_frame(parser):
    rtr = can.Message(arbitration_id=0x200, is_remote_frame=True, dlc=8, is_extended_id=False)
    assert parser.decode(rtr).reason is RejectReason.BAD_LENGTH


@pytest.mark.parametrize("byte", range(8))
def test_any_corrupted_byte_is_bad_crc(db, parser, byte):
    good = CanPacker(db).pack("VEHICLE_STATUS", STATUS)
    bad = bytearray(good.data)
    bad[byte] ^= 0x01
    r = parser.decode(can.Message(arbitration_id=0x200, data=bad, is_extended_id=False))
    assert (r.ok, r.name, r.reason, r.signals) == (False, "VEHICLE_STATUS", RejectReason.BAD_CRC, {})


def test_value_outside_the_dbc_range_is_a_decode_error(parser):
    # TRACK_SPEED_CMD LEFT = raw 20 000 (0x4E20) = 20 m/s > max 10 m/s; CRC correct, so only the range fails.
    r = parser.decode(frame(0x100, bytes([0x20, 0x4E, 0, 0, 0, 0, 0])))
    assert (r.ok, r.name, r.reason) == (False, "TRACK_SPEED_CMD", RejectReason.DECODE_ERROR)
    # The same frame at raw 10 000 (0x2710) = 10 m/s is the edge and passes.
    assert parser.decode(frame(0x100, bytes([0x10, 0x27, 0, 0, 0, 0, 0]))).signals["LEFT_SPEED_CMD"] == pytest.approx(10.0)


@pytest.mark.parametrize(("arbitration_id", "byte0"), [
    (0x200, 0x03),  # DRIVE_MODE 3: no such mode (MANNED 0, UNMANNED 1, ESTOP 2)
    (0x232, 0x03),  # FIX_TYPE 3: in [0, 5] but not in the value table
    (0x101, 0x04),  # GATE_STATE 4 (3 bits allow up to 7)
])
def test_undefined_enumeration_value_is_a_decode_error(parser, arbitration_id, byte0):
    assert parser.decode(frame(arbitration_id, bytes([byte0, 0, 0, 0, 0, 0, 0]))).reason is RejectReason.DECODE_ERROR


def test_counter_and_signals_of_a_good_frame(parser):
    # VEHICLE_STATUS: DRIVE_MODE 1, faults 0x04, left raw −750 (0xFD12), right 8333 (0x208D), counter 0xB.
    r = parser.decode(frame(0x200, bytes([0x01, 0x04, 0x12, 0xFD, 0x8D, 0x20, 0x0B])))
    assert r.ok and r.counter == 11
    assert r.signals["DRIVE_MODE"] == 1 and r.signals["VEHICLE_FAULTS"] == 4
    assert r.signals["LEFT_SPEED_MEAS"] == pytest.approx(-0.750) and r.signals["RIGHT_SPEED_MEAS"] == pytest.approx(8.333)


def test_high_nibble_of_byte_6_is_not_the_counter(parser):
    r = parser.decode(frame(0x200, bytes([0x01, 0, 0, 0, 0, 0, 0xF3])))
    assert r.ok and r.counter == 3
