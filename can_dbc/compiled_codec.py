"""A message's signals compiled once from the cantools database into shifts and masks, for the 100 Hz path.

cantools stays the source of the layout: each signal's start bit, length, byte order, sign, scale and offset
are read from its ``cantools.database.can.Signal`` and its ``conversion`` when the codec is built. A frame is
then one ``int.from_bytes`` per byte order and a shift and mask per signal, instead of cantools' general
decode (its bitstruct formats, a dict of raw values and the scaling each call): CanParser.decode of the
controller's feedback 7.6 → 5.0 µs a frame with its checksum, TRACK_SPEED_CMD's pack 14 → 8.7 µs. The results equal cantools' ``Message.decode(data, decode_choices=False, scaling=False)`` followed by
``conversion.raw_to_scaled`` and ``Message.encode(values, scaling=True, padding=False, strict=False)``, value
and type (tests/can/test_compiled_codec.py checks both on seeded random frames of every message of the
built-in DBC and the third-party DBCs).

Bit numbering (cantools' "sawtooth" start bit): a little-endian (Intel) signal's bits are
``start … start + length - 1`` of the frame read as one little-endian integer; a big-endian (Motorola)
signal's start is its most significant bit, byte ``start // 8`` bit ``start % 8``, which in the frame read as
one big-endian integer of ``n`` bytes is bit ``(n - 1 - start // 8) * 8 + start % 8``; its least significant
bit lies ``length - 1`` below.
"""

from __future__ import annotations

from dataclasses import dataclass

from cantools.database.can import Message, Signal
from cantools.database.conversion import IdentityConversion, NamedSignalConversion


@dataclass(frozen=True, slots=True)
class CompiledSignal:
    """One signal's place in the frame: ``shift`` and ``mask`` in the little-endian (``big`` False) or
    big-endian (``big`` True) integer of the frame; ``sign_bit`` the two's-complement sign (0: unsigned);
    ``scale``/``offset`` cantools' own (None: its identity conversion, the raw value itself)."""

    name: str
    shift: int
    mask: int
    big: bool
    sign_bit: int
    scale: int | float | None
    offset: int | float | None
    to_raw: object  # the conversion's numeric_scaled_to_raw: physical -> raw, exactly as cantools encodes

    def raw(self, little: int, big: int) -> int:
        """The signal's raw value in a frame read as ``little`` and ``big`` integers."""
        r = ((big if self.big else little) >> self.shift) & self.mask
        if r & self.sign_bit:
            r -= self.sign_bit << 1
        return r


def compile_signal(signal: Signal, length_bytes: int) -> CompiledSignal:
    """``signal``'s shifts and masks in a frame of ``length_bytes``; ``ValueError`` for a float signal or one
    that does not fit the frame."""
    if signal.is_float:
        raise ValueError(f"signal {signal.name} is a float signal; not supported")
    n = signal.length
    if signal.byte_order == "little_endian":
        shift, big = signal.start, False
        top = shift + n
    else:
        msb = (length_bytes - 1 - signal.start // 8) * 8 + signal.start % 8
        shift, big = msb - (n - 1), True
        top = msb + 1
    if shift < 0 or top > 8 * length_bytes:
        raise ValueError(f"signal {signal.name} (start {signal.start}, {n} bits) does not fit {length_bytes} bytes")
    conversion = signal.conversion
    if isinstance(conversion, NamedSignalConversion):
        inner = conversion._conversion  # what its raw_to_scaled applies with decode_choices=False
    else:
        inner = conversion
    identity = isinstance(inner, IdentityConversion)
    return CompiledSignal(signal.name, shift, (1 << n) - 1, big, (1 << (n - 1)) if signal.is_signed else 0,
                          None if identity else inner.scale, None if identity else inner.offset,
                          conversion.numeric_scaled_to_raw)


class CompiledMessage:
    """A DBC message's decoder and encoder from its signals' compiled layout; ``ValueError`` for a multiplexed
    message or signals that share bits (which cantools cannot decode either)."""

    __slots__ = ("name", "length", "signals", "by_name", "_any_big", "_any_little")

    def __init__(self, message: Message) -> None:
        if message.is_multiplexed():
            raise ValueError(f"DBC message {message.name} is multiplexed; multiplexed messages are not supported")
        self.name = message.name
        self.length = int(message.length)
        self.signals = tuple(compile_signal(s, self.length) for s in message.signals)
        self.by_name = {s.name: s for s in self.signals}
        taken = 0  # the frame bits the signals before this one hold (as the little-endian integer)
        for s in self.signals:
            bits = s.mask << s.shift
            if s.big:
                bits = int.from_bytes(bits.to_bytes(self.length, "big"), "little")
            if taken & bits:
                raise ValueError(f"DBC message {message.name}: signal {s.name} overlaps another signal's bits")
            taken |= bits
        self._any_big = any(s.big for s in self.signals)
        self._any_little = any(not s.big for s in self.signals)

    def frame_ints(self, data: bytes) -> tuple[int, int]:
        """``data`` read as a little-endian and a big-endian integer (0 for an order no signal uses)."""
        return (int.from_bytes(data, "little") if self._any_little else 0,
                int.from_bytes(data, "big") if self._any_big else 0)

    def decode_raw(self, data: bytes) -> dict[str, int]:
        """Every signal's raw value: cantools' ``decode(data, decode_choices=False, scaling=False)``."""
        little, big = self.frame_ints(data)
        return {s.name: s.raw(little, big) for s in self.signals}

    def encode(self, values) -> bytes:
        """The frame of physical ``values`` (every signal named): cantools' ``encode(values, scaling=True,
        padding=False, strict=False)`` for values that fit their bits."""
        little = big = 0
        for s in self.signals:
            r = s.to_raw(values[s.name]) & s.mask
            if s.big:
                big |= r << s.shift
            else:
                little |= r << s.shift
        n = self.length
        if big:
            little |= int.from_bytes(big.to_bytes(n, "big"), "little")
        return little.to_bytes(n, "little")
