"""The built-in protocol's end-to-end layout written out directly (docs/can_protocol.md): alive counter and CRC-8
SAE J1850 — the reference the tests hold the general protection code (can_dbc/protected_layout.py) to.

Layout (all messages, DLC 8): ``COUNTER`` is the low nibble of byte 6 (bits 48–51), ``CRC`` is
byte 7. The CRC covers the 11-bit id as two bytes big-endian followed by payload bytes 0–6, so a
frame copied onto another id fails the check.
"""

from __future__ import annotations

from can_dbc.crc8 import crc8_sae_j1850

COUNTER_SIGNAL = "COUNTER"
CRC_SIGNAL = "CRC"
E2E_SIGNALS = frozenset({COUNTER_SIGNAL, CRC_SIGNAL})
COUNTER_MODULO = 16
COUNTER_BYTE = 6
CRC_BYTE = 7
FRAME_LENGTH = 8
MAX_STANDARD_ID = 0x7FF


def crc8(data: bytes) -> int:
    """CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor-out 0xFF) of ``data``; check value of b"123456789" is 0x4B."""
    return crc8_sae_j1850(bytes(data))


def frame_crc(arbitration_id: int, data: bytes) -> int:
    """The CRC byte of a frame: over ``arbitration_id`` (2 bytes big-endian) + ``data[0:7]``.

    ``arbitration_id`` must be an 11-bit id and ``data`` at least 7 bytes (``ValueError`` otherwise).
    """
    if not 0 <= arbitration_id <= MAX_STANDARD_ID:
        raise ValueError(f"arbitration id {arbitration_id:#x} is not an 11-bit CAN id")
    if len(data) < CRC_BYTE:
        raise ValueError(f"frame data has {len(data)} bytes, the CRC covers bytes 0-6")
    return crc8_sae_j1850(arbitration_id.to_bytes(2, "big") + bytes(data[:CRC_BYTE]))


def crc_ok(arbitration_id: int, data: bytes) -> bool:
    """Whether byte 7 of an 8-byte frame matches its CRC (False for any other length or a non-11-bit id)."""
    if len(data) != FRAME_LENGTH or not 0 <= arbitration_id <= MAX_STANDARD_ID:
        return False
    return frame_crc(arbitration_id, data) == data[CRC_BYTE]


def frame_counter(data: bytes) -> int:
    """The alive counter of a frame: the low nibble of byte 6."""
    return data[COUNTER_BYTE] & 0x0F


def next_counter(counter: int) -> int:
    """The counter value that follows ``counter``: +1 mod 16 (15 -> 0)."""
    return (counter + 1) % COUNTER_MODULO


def counter_step(previous: int, current: int) -> int:
    """How far ``current`` is ahead of ``previous`` mod 16: 1 in sequence, 0 repeated, 2..15 skipped / out of order."""
    return (current - previous) % COUNTER_MODULO
