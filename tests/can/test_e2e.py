"""CRC-8 SAE J1850 and the alive counter helpers."""

import pytest

from can_dbc.e2e import counter_step, crc8, crc_ok, frame_counter, frame_crc, next_counter


def bitwise_crc8_j1850(data: bytes) -> int:
    """Test oracle: the textbook MSB-first CRC (poly 0x1D, init 0xFF, xor-out 0xFF), bit by bit."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def test_catalogue_check_value():
    # reveng catalogue, CRC-8/SAE-J1850: check = 0x4B for b"123456789".
    assert crc8(b"123456789") == 0x4B
    assert bitwise_crc8_j1850(b"123456789") == 0x4B  # the oracle agrees with the catalogue


def test_hand_worked_frame():
    # ESTOP (id 0x080), ESTOP_ACTIVE = 1, ESTOP_SOURCE = BUTTON (2), counter 0:
    # byte 0 = 1 | 2 << 1 = 0x05, bytes 1–6 = 0. CRC input: 00 80 | 05 00 00 00 00 00 00.
    data = bytes([0x05, 0, 0, 0, 0, 0, 0, 0x00])
    assert frame_crc(0x080, data) == bitwise_crc8_j1850(bytes([0x00, 0x80, 0x05, 0, 0, 0, 0, 0, 0])) == 0xF4
    assert crc_ok(0x080, data[:7] + bytes([0xF4]))
    assert not crc_ok(0x080, data[:7] + bytes([0xF5]))


def test_crc_covers_the_id():
    # The same payload on another id must fail: a frame cannot be replayed onto a different message.
    data = bytes([0x05, 0, 0, 0, 0, 0, 0])
    good = data + bytes([frame_crc(0x080, data + b"\0")])
    assert crc_ok(0x080, good) and not crc_ok(0x081, good)


def test_crc_ignores_nothing_but_byte_7():
    data = bytearray(range(1, 8)) + bytearray([0])
    data[7] = frame_crc(0x200, data)
    for i in range(7):  # a single flipped bit in any covered byte is detected (CRC-8 detects all 1-bit errors)
        corrupt = bytearray(data)
        corrupt[i] ^= 0x10
        assert not crc_ok(0x200, bytes(corrupt))


def test_crc_ok_rejects_wrong_length_and_non_standard_id():
    assert not crc_ok(0x200, bytes(7))
    assert not crc_ok(0x800, bytes(8))  # 0x800 is not an 11-bit id
    with pytest.raises(ValueError, match="11-bit"):
        frame_crc(0x800, bytes(8))


def test_counter_helpers():
    assert next_counter(14) == 15 and next_counter(15) == 0  # 15 + 1 mod 16 = 0
    assert counter_step(15, 0) == 1  # rollover is in sequence
    assert counter_step(3, 3) == 0  # repeated
    assert counter_step(3, 5) == 2  # one frame lost
    assert counter_step(5, 3) == 14  # (3 − 5) mod 16: out of order
    assert frame_counter(bytes([0, 0, 0, 0, 0, 0, 0xA7, 0])) == 7  # low nibble of byte 6
