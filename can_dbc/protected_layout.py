"""Where a message's alive counter and checksum sit in its frame, and how they are written and checked.

``ProtectedLayout`` ties a DBC message to its ``MessageProtection`` (can_dbc/protection.py): it finds the
counter and checksum signals, learns each one's bits in the frame by encoding one bit at a time through
cantools (so Intel and Motorola byte order, any start bit and any width are handled by the DBC's own
codec), and then reads and writes them with plain bit masks — no second cantools call per frame. Anything
that does not fit is a ``ValueError`` naming the message and the signal: a missing signal, a checksum
field narrower or wider than the scheme's, a covered byte outside the frame or inside the checksum, an id
that does not fit the id bytes a CRC covers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from cantools.database.can import Message

from can_dbc.crc8 import crc8_autosar, crc8_sae_j1850
from can_dbc.protection import CHECKSUM_BITS, CRC_SCHEMES, MessageProtection, checksum

@dataclass(frozen=True)
class BitField:
    """One signal's bits in a frame: ``bits[i]`` = (byte, mask) of the value's bit i (LSB first). A field whose
    bits run upwards inside one byte (the usual counter nibble or checksum byte) is read and written with one
    shift and mask (``packed``); any other layout bit by bit."""

    name: str
    bits: tuple[tuple[int, int], ...]

    @property
    def width(self) -> int:
        return len(self.bits)

    @property
    def modulo(self) -> int:
        return 1 << len(self.bits)

    @cached_property
    def packed(self) -> tuple[int, int, int] | None:
        """(byte, shift, mask) when the field is contiguous inside one byte, LSB lowest; else None."""
        byte, first = self.bits[0]
        shift = first.bit_length() - 1
        if all(b == byte and m == 1 << (shift + i) for i, (b, m) in enumerate(self.bits)):
            return byte, shift, (1 << len(self.bits)) - 1
        return None

    def read(self, data: bytes) -> int:
        packed = self.packed
        if packed is not None:
            return data[packed[0]] >> packed[1] & packed[2]
        value = 0
        for i, (byte, mask) in enumerate(self.bits):
            if data[byte] & mask:
                value |= 1 << i
        return value

    def write(self, data: bytearray, value: int) -> None:
        packed = self.packed
        if packed is not None:
            byte, shift, mask = packed
            data[byte] = (data[byte] & ~(mask << shift) & 0xFF) | ((value & mask) << shift)
            return
        for i, (byte, mask) in enumerate(self.bits):
            if value >> i & 1:
                data[byte] |= mask
            else:
                data[byte] &= ~mask & 0xFF

    @property
    def byte_set(self) -> frozenset[int]:
        return frozenset(b for b, _ in self.bits)


@dataclass(frozen=True)
class ProtectedLayout:
    """The counter and checksum fields of one message (either may be None) under ``protection``."""

    message: Message
    protection: MessageProtection
    counter: BitField | None
    checksum: BitField | None
    freshness: BitField | None = None  # authenticated mode (can_dbc/secoc.py): the truncated freshness value
    mac: BitField | None = None  # … and the truncated MAC

    @cached_property
    def e2e_names(self) -> frozenset[str]:
        return frozenset(f.name for f in (self.counter, self.checksum, self.freshness, self.mac) if f is not None)

    def seal(self, frame_id: int, data: bytearray) -> None:
        """Write the checksum of ``data`` (its checksum bits first cleared) into ``data``."""
        if self.checksum is None:
            return
        self.checksum.write(data, 0)
        self.checksum.write(data, self._compute(frame_id, data))

    def checksum_ok(self, frame_id: int, data: bytes) -> bool:
        """Whether the checksum field of ``data`` holds the checksum of the rest."""
        if self.checksum is None:
            return True
        received = self.checksum.read(data)
        cleared = bytearray(data)
        self.checksum.write(cleared, 0)
        return self._compute(frame_id, cleared) == received

    @cached_property
    def _crc(self):
        """CRC schemes: (the crcmod function, id bytes, the covered bytes as a slice when contiguous, else a tuple)."""
        if self.protection.scheme not in CRC_SCHEMES or self.checksum is None:
            return None
        covered = self.protection.covered_bytes
        if covered is None:
            covered = tuple(i for i in range(self.message.length) if i not in self.checksum.byte_set)
        run = slice(covered[0], covered[-1] + 1) if covered and list(covered) == list(
            range(covered[0], covered[-1] + 1)) else tuple(covered)
        return (crc8_sae_j1850 if self.protection.scheme == "crc8_sae_j1850" else crc8_autosar,
                self.protection.id_bytes, run)

    def _compute(self, frame_id: int, cleared: bytearray) -> int:
        crc = self._crc
        if crc is None:
            return checksum(self.protection, frame_id, bytes(cleared), self.checksum.byte_set)
        crc8, id_bytes, run = crc
        body = bytes(cleared[run]) if isinstance(run, slice) else bytes(cleared[i] for i in run)
        return crc8(frame_id.to_bytes(id_bytes, "big") + body if id_bytes else body)


def protected_layout(message: Message, protection: MessageProtection) -> ProtectedLayout:
    """The layout of ``message`` under ``protection``; ``ValueError`` naming what does not fit."""
    where = f"message {message.name} ({_id_text(message)})"
    counter = _field(message, protection.counter_signal, "counter_signal") if protection.has_counter else None
    field = None
    if protection.has_checksum:
        field = _field(message, protection.checksum_signal, "checksum_signal")
        want = CHECKSUM_BITS[protection.scheme]
        if field.width != want:
            raise ValueError(f"{where}: {protection.scheme} needs a {want}-bit checksum; signal "
                             f"{protection.checksum_signal} has {field.width} bits")
    elif protection.scheme in CHECKSUM_BITS:
        raise ValueError(f"{where}: scheme {protection.scheme} needs a checksum_signal")
    if protection.scheme in CRC_SCHEMES:
        if message.is_extended_frame and protection.id_bytes == 2:
            raise ValueError(f"{where}: a 29-bit id does not fit id_bytes = 2; use 4 (or 0: no id in the CRC)")
        covered = protection.covered_bytes or ()
        outside = [b for b in covered if not 0 <= b < message.length]
        if outside:
            raise ValueError(f"{where}: covered_bytes {outside} lie outside its {message.length} bytes")
        inside = sorted(set(covered) & field.byte_set) if field is not None else []
        if inside:
            raise ValueError(f"{where}: covered_bytes {inside} hold the checksum {protection.checksum_signal}")
    if protection.scheme in ("comma_body", "toyota", "honda") and field is not None \
            and field.byte_set != {message.length - 1}:
        raise ValueError(f"{where}: the {protection.scheme} checksum sits in the last byte ({message.length - 1}); "
                         f"signal {protection.checksum_signal} occupies bytes {sorted(field.byte_set)}")
    freshness = mac = None
    if protection.can_authenticate:
        freshness = _field(message, protection.freshness_signal, "freshness_signal")
        mac = _field(message, protection.mac_signal, "mac_signal")
        if mac.width < 16 or freshness.width < 4:
            raise ValueError(f"{where}: an authenticator needs a MAC of at least 16 bits and a freshness value of "
                             f"at least 4 (signals {mac.name}: {mac.width}, {freshness.name}: {freshness.width})")
    fields = [f for f in (counter, field, freshness, mac) if f is not None]
    for i, a in enumerate(fields):
        for b in fields[i + 1:]:
            if any(m1 & m2 for b1, m1 in a.bits for b2, m2 in b.bits if b1 == b2):
                raise ValueError(f"{where}: {a.name} and {b.name} overlap")
    return ProtectedLayout(message, protection, counter, field, freshness, mac)


def _field(message: Message, name: str | None, key: str) -> BitField:
    signals = {s.name: s for s in message.signals}
    if name not in signals:
        raise ValueError(f"message {message.name} ({_id_text(message)}): {key} {name!r} is not one of its signals "
                         f"({', '.join(signals) or 'none'})")
    sig = signals[name]
    if sig.is_float or sig.is_signed or sig.scale != 1 or sig.offset != 0:
        raise ValueError(f"message {message.name}: {key} {name} must be an unsigned integer signal (scale 1, offset 0)")
    zeros = {s.name: 0 for s in message.signals}
    bits = []
    for i in range(sig.length):
        data = message.encode({**zeros, name: 1 << i}, scaling=False, padding=False, strict=False)
        set_bits = [(b, v) for b, v in enumerate(data) if v]
        if len(set_bits) != 1 or bin(set_bits[0][1]).count("1") != 1:
            raise ValueError(f"message {message.name}: signal {name}'s bit {i} does not map to one frame bit")
        bits.append(set_bits[0])
    return BitField(name, tuple(bits))


def _id_text(message: Message) -> str:
    return f"0x{message.frame_id:08X}, 29-bit" if message.is_extended_frame else f"0x{message.frame_id:03X}"
