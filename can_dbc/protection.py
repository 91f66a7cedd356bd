"""End-to-end protection of a message, by name: which counter and checksum a vehicle's DBC uses and how the
checksum is computed. The built-in protocol's is ``crc8_sae_j1850`` over the 11-bit id (two bytes) and
bytes 0–6 (can_dbc/e2e.py); a vehicle's own DBC names its scheme per message in the configuration.

Schemes:

- ``none`` — no counter, no checksum;
- ``counter`` — an alive counter alone;
- ``crc8_sae_j1850`` — CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor-out 0xFF) over ``id_bytes`` of the id
  (big-endian) and the covered bytes;
- ``crc8_autosar`` — CRC-8 AUTOSAR (CRC-8H2F: poly 0x2F, init 0xFF, xor-out 0xFF), the same coverage;
- ``comma_body`` — the comma body's checksum of opendbc's DBC collection: CRC-8 with poly 0xD5, init 0xFF,
  over the payload bytes from the second-last down to the first (the checksum in the last byte);
- ``toyota`` — Toyota's: (length + the id's bytes + every byte but the last) mod 256, in the last byte;
- ``honda`` — Honda's 4-bit checksum: 8 − the sum of every nibble of the id and of the payload (the last
  byte's high nibble only), + 3 for a 29-bit id, mod 16, in the last byte's low nibble.

Each checksum is computed over the frame with the checksum signal's own bits cleared, so where the signal
sits is the DBC's business; ``covered_bytes`` (CRC schemes) names the bytes it covers, default every byte
but those of the checksum signal.

A message may also carry an authenticator in the manner of AUTOSAR SecOC (``freshness_signal`` and
``mac_signal``, both or neither; can_dbc/secoc.py): with a key configured, the sender writes a truncated
freshness value and a truncated CMAC before the checksum is sealed, and the receiver rejects a frame whose
MAC does not verify. Without a key both are sent as 0 and not checked.
"""

from __future__ import annotations

from typing import Literal

import pydantic
from pydantic import Field

from can_dbc.crc8 import crc8_autosar, crc8_poly_d5, crc8_sae_j1850
from foundation.config import StrictModel

Scheme = Literal["none", "counter", "crc8_sae_j1850", "crc8_autosar", "comma_body", "toyota", "honda"]
CRC_SCHEMES = ("crc8_sae_j1850", "crc8_autosar")
CHECKSUM_BITS = {"crc8_sae_j1850": 8, "crc8_autosar": 8, "comma_body": 8, "toyota": 8, "honda": 4}


class MessageProtection(StrictModel):
    """How one message is protected: the scheme, its counter and checksum signals, what a CRC covers."""

    scheme: Scheme = "crc8_sae_j1850"
    counter_signal: str | None = Field("COUNTER", description="the alive counter's signal (None: none)")
    checksum_signal: str | None = Field("CRC", description="the checksum's signal (None: none)")
    id_bytes: Literal[0, 2, 4] = Field(2, description="CRC schemes: the id's bytes (big-endian) the CRC covers")
    covered_bytes: tuple[int, ...] | None = Field(
        None, description="CRC schemes: the payload bytes the CRC covers (None: all but the checksum's)")
    freshness_signal: str | None = Field(None, description="authenticated mode: the truncated freshness value's "
                                                           "signal (with mac_signal; None: not authenticated)")
    mac_signal: str | None = Field(None, description="authenticated mode: the truncated MAC's signal")

    @pydantic.model_validator(mode="after")
    def _freshness_and_mac_together(self):
        if (self.freshness_signal is None) != (self.mac_signal is None):
            raise ValueError("freshness_signal and mac_signal come together: name both or neither")
        return self

    @property
    def can_authenticate(self) -> bool:
        return self.mac_signal is not None

    @property
    def has_checksum(self) -> bool:
        return self.scheme in CHECKSUM_BITS and self.checksum_signal is not None

    @property
    def has_counter(self) -> bool:
        return self.scheme != "none" and self.counter_signal is not None


def checksum(protection: MessageProtection, frame_id: int, data: bytes, checksum_bytes: frozenset[int]) -> int:
    """The checksum of a frame whose checksum signal's bits are already cleared in ``data``;
    ``checksum_bytes``: the bytes that signal occupies (left out of a CRC's default coverage)."""
    scheme = protection.scheme
    if scheme in CRC_SCHEMES:
        covered = protection.covered_bytes
        if covered is None:
            covered = tuple(i for i in range(len(data)) if i not in checksum_bytes)
        payload = frame_id.to_bytes(protection.id_bytes, "big") if protection.id_bytes else b""
        payload += bytes(data[i] for i in covered)
        return (crc8_sae_j1850 if scheme == "crc8_sae_j1850" else crc8_autosar)(payload)
    if scheme == "comma_body":
        return _comma_body(data)
    if scheme == "toyota":
        return _toyota(frame_id, data)
    if scheme == "honda":
        return _honda(frame_id, data)
    raise ValueError(f"scheme {scheme!r} has no checksum")


def _comma_body(data: bytes) -> int:
    return crc8_poly_d5(bytes(reversed(data[:-1])))


def _toyota(frame_id: int, data: bytes) -> int:
    total = len(data) + sum(frame_id.to_bytes((frame_id.bit_length() + 7) // 8 or 1, "big"))
    return (total + sum(data[:-1])) & 0xFF


def _honda(frame_id: int, data: bytes) -> int:
    total = sum((frame_id >> shift) & 0xF for shift in range(0, max(frame_id.bit_length(), 1), 4))
    for i, byte in enumerate(data):
        if i == len(data) - 1:
            byte >>= 4
        total += (byte & 0xF) + (byte >> 4)
    total = 8 - total + (3 if frame_id > 0x7FF else 0)
    return total & 0xF
