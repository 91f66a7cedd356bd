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

from cantools.database.can import Message

from can_dbc.protection import CHECKSUM_BITS, CRC_SCHEMES, MessageProtection, checksum

MAX_STANDARD_ID = 0x7FF


@dataclass(frozen=True)
class BitField:
    """One signal's bits in a frame: ``bits[i]`` = (byte, mask) of the value's bit i (LSB first)."""

    name: str
    bits: tuple[tuple[int, int], ...]

    @property
    def width(self) -> int:
        return len(self.bits)

    @property
    def modulo(self) -> int:
        return 1 << len(self.bits)

    def read(self, data: bytes) -> int:
        value = 0
        for i, (byte, mask) in enumerate(self.bits):
            if data[byte] & mask:
                value |= 1 << i
        return value

    def write(self, data: bytearray, value: int) -> None:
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

    @property
    def e2e_names(self) -> frozenset[str]:
        return frozenset(f.name for f in (self.counter, self.checksum) if f is not None)

    def seal(self, frame_id: int, data: bytearray) -> None:
        """Write the checksum of ``data`` (its checksum bits first cleared) into ``data``."""
        if self.checksum is None:
            return
        self.checksum.write(data, 0)
        self.checksum.write(data, checksum(self.protection, frame_id, bytes(data), self.checksum.byte_set))

    def checksum_ok(self, frame_id: int, data: bytes) -> bool:
        """Whether the checksum field of ``data`` holds the checksum of the rest."""
        if self.checksum is None:
            return True
        received = self.checksum.read(data)
        cleared = bytearray(data)
        self.checksum.write(cleared, 0)
        return checksum(self.protection, frame_id, bytes(cleared), self.checksum.byte_set) == received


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
    if counter is not None and field is not None and counter.byte_set & field.byte_set \
            and any(m1 & m2 for b1, m1 in counter.bits for b2, m2 in field.bits if b1 == b2):
        raise ValueError(f"{where}: counter {counter.name} and checksum {field.name} overlap")
    return ProtectedLayout(message, protection, counter, field)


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
