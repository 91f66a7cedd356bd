"""The named end-to-end protection schemes (can_dbc/protection.py): the built-in protocol's CRC to the bit,
CRC-8 AUTOSAR's check value, and the checksums of opendbc's DBC collection reproduced on frames whose
checksums opendbc's own functions computed (tests/data/third_party/opendbc/)."""

from __future__ import annotations

import json
from pathlib import Path

import cantools
import pytest

from can_dbc.database import load_database
from can_dbc.e2e import CRC_BYTE, frame_crc
from can_dbc.packer import CanPacker
from can_dbc.protection import MessageProtection, checksum
from tests.can.round_trip_values import ROUND_TRIPS

OPENDBC = Path(__file__).resolve().parents[1] / "data" / "third_party" / "opendbc"
VECTORS = json.loads((OPENDBC / "checksum_vectors.json").read_text())


def test_the_builtin_scheme_is_the_protocols_crc_on_every_message():
    db = load_database()
    packer = CanPacker(db)
    builtin = MessageProtection()  # crc8_sae_j1850 over 2 id bytes and every byte but the CRC's (7)
    for name, (values, _) in ROUND_TRIPS.items():
        msg = packer.pack(name, values)
        data = bytearray(msg.data)
        data[CRC_BYTE] = 0
        assert checksum(builtin, msg.arbitration_id, bytes(data), frozenset({CRC_BYTE})) == msg.data[CRC_BYTE] \
            == frame_crc(msg.arbitration_id, bytes(msg.data))


def test_crc8_autosar_has_its_check_value_and_covers_what_it_is_told():
    autosar = MessageProtection(scheme="crc8_autosar", id_bytes=0)
    # the standard check value of CRC-8/AUTOSAR over b"123456789" is 0xDF
    assert checksum(autosar, 0, b"123456789", frozenset()) == 0xDF
    # covering bytes 0–3 only: bytes 4–7 do not change it
    first_four = MessageProtection(scheme="crc8_autosar", id_bytes=0, covered_bytes=(0, 1, 2, 3))
    a = checksum(first_four, 0x7FF, bytes([1, 2, 3, 4, 9, 9, 9, 0]), frozenset({7}))
    b = checksum(first_four, 0x7FF, bytes([1, 2, 3, 4, 0, 0, 0, 0]), frozenset({7}))
    assert a == b == checksum(autosar, 0, bytes([1, 2, 3, 4]), frozenset())
    # with 4 id bytes a 29-bit id is covered: another id, another CRC
    with_id = MessageProtection(scheme="crc8_autosar", id_bytes=4)
    assert checksum(with_id, 0x18DAF130, bytes(8), frozenset({7})) != checksum(with_id, 0x18DAF131, bytes(8),
                                                                                frozenset({7}))


@pytest.mark.parametrize("scheme, key", [("comma_body", "body"), ("toyota", "toyota"), ("honda", "honda")])
def test_opendbcs_checksums_are_reproduced(scheme, key):
    protection = MessageProtection(scheme=scheme, checksum_signal="CHECKSUM")
    rows = VECTORS[key]
    # seeded random payloads: six of each id (body: 0x201 and 0x250; toyota: 0x2E4; honda: 0x33D, 0x18DAF130)
    assert len(rows) == {"body": 12, "toyota": 6, "honda": 12}[key]
    for frame_id, payload, expected in rows:
        data = bytes.fromhex(payload)
        assert checksum(protection, frame_id, data, frozenset({len(data) - 1})) == expected, (frame_id, payload)


def test_honda_adds_three_for_a_29_bit_id():
    honda = MessageProtection(scheme="honda", checksum_signal="CHECKSUM")
    data = bytes(8)
    # id 0x123 (11-bit): 8 − (1 + 2 + 3) = 2; the same nibbles as a 29-bit id 0x1230: 8 − 6 + 3 = 5
    assert checksum(honda, 0x123, data, frozenset({7})) == 2
    assert checksum(honda, 0x1230, data, frozenset({7})) == 5


def test_the_third_party_dbcs_load_and_a_29_bit_message_round_trips():
    body = cantools.database.load_file(OPENDBC / "comma_body.dbc")
    torque = body.get_message_by_name("TORQUE_CMD")
    assert {s.name for s in torque.signals} == {"TORQUE_L", "TORQUE_R", "COUNTER", "CHECKSUM"}
    gm = cantools.database.load_file(OPENDBC / "gm_global_a_lowspeed_1818125.dbc", strict=False)
    extended = [m for m in gm.messages if m.is_extended_frame]
    assert len(extended) == 365 and all(m.frame_id > 0x7FF for m in extended)  # 29-bit GMLAN ids
    m = extended[0]
    values = {s.name: (s.minimum if s.minimum is not None else 0) for s in m.signals}
    data = m.encode(values, strict=False)
    assert m.decode(data, decode_choices=False) == pytest.approx(values)
