"""Per-signal range data derived once from the DBC, shared by the packer and the parser.

Both directions enforce the same contract: a numeric signal lies in the DBC ``[min, max]``, an
enumerated signal holds one of its ``VAL_`` values, an integer signal (scale 1, offset 0) holds an
integer. Bounds are kept in raw (integer) units too, so the parser checks integers, never floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from cantools.database.can import Message, Signal

from can_dbc.protected_layout import ProtectedLayout

# DBC min/max are decimal text; (max - offset) / scale lands within float noise of an integer.
_RAW_BOUND_ROUNDING_DIGITS = 6


@dataclass(frozen=True)
class SignalSpec:
    """What one payload signal accepts; ``choices`` is None for a plain numeric signal."""

    name: str
    minimum: float
    maximum: float
    raw_min: int
    raw_max: int
    is_integer: bool
    unit: str
    choices: dict[int, str] | None
    signal: Signal

    def describe_range(self) -> str:
        """Human-readable accepted values, for error messages."""
        if self.choices is not None:
            return "one of " + ", ".join(f"{k} {v}" for k, v in sorted(self.choices.items()))
        unit = f" {self.unit}" if self.unit else ""
        return f"[{_fmt(self.minimum)}, {_fmt(self.maximum)}]{unit}"

    def raw_ok(self, raw: int) -> bool:
        """Whether a decoded raw value is allowed (in range, and a defined choice for an enum)."""
        if self.choices is not None:
            return raw in self.choices
        return self.raw_min <= raw <= self.raw_max


@dataclass(frozen=True)
class MessageSpec:
    """A message of the DBC with its payload signals (everything but its counter and checksum) and where its
    counter and checksum sit (``layout``)."""

    name: str
    frame_id: int
    length: int
    message: Message
    payload: tuple[SignalSpec, ...]
    layout: ProtectedLayout

    @property
    def is_extended(self) -> bool:
        return bool(self.message.is_extended_frame)

    @cached_property
    def payload_names(self) -> frozenset[str]:
        return frozenset(s.name for s in self.payload)


def message_spec(message: Message, layout: ProtectedLayout) -> MessageSpec:
    """Build the spec of one DBC message under its protection ``layout``; ``ValueError`` for a multiplexed
    message (not supported) or a signal whose [min|max] leaves no raw value."""
    if message.is_multiplexed():
        raise ValueError(f"DBC message {message.name} is multiplexed; multiplexed messages are not supported")
    payload = tuple(_signal_spec(message.name, s) for s in message.signals if s.name not in layout.e2e_names)
    return MessageSpec(message.name, message.frame_id, message.length, message, payload, layout)


def raw_bounds(s: Signal) -> tuple[int, int]:
    """The raw integer range a signal's bits can hold (two's complement when signed)."""
    if s.is_signed:
        return -(1 << (s.length - 1)), (1 << (s.length - 1)) - 1
    return 0, (1 << s.length) - 1


def _signal_spec(message_name: str, s: Signal) -> SignalSpec:
    """A DBC [min|max] of 0|0 (many public DBCs write it for "not given") or none at all means the whole raw range."""
    scale, offset = float(s.scale), float(s.offset)
    bit_lo, bit_hi = raw_bounds(s)
    if s.is_float:
        raise ValueError(f"DBC signal {message_name}.{s.name} is a float signal; not supported")
    if s.minimum is None or s.maximum is None or (s.minimum == 0 and s.maximum == 0):
        minimum, maximum = sorted((bit_lo * scale + offset, bit_hi * scale + offset))
    else:
        minimum, maximum = float(s.minimum), float(s.maximum)
    raw_a = (minimum - offset) / scale
    raw_b = (maximum - offset) / scale
    raw_lo, raw_hi = sorted((raw_a, raw_b))
    raw_min = max(bit_lo, math.ceil(round(raw_lo, _RAW_BOUND_ROUNDING_DIGITS)))
    raw_max = min(bit_hi, math.floor(round(raw_hi, _RAW_BOUND_ROUNDING_DIGITS)))
    if raw_min > raw_max:
        raise ValueError(f"DBC signal {message_name}.{s.name}: its range [{_fmt(minimum)}, {_fmt(maximum)}] holds no "
                         f"value of its {s.length} bits")
    choices = {int(k): str(v) for k, v in s.choices.items()} if s.choices else None
    return SignalSpec(
        name=s.name, minimum=float(minimum), maximum=float(maximum), raw_min=raw_min, raw_max=raw_max,
        is_integer=(scale == 1.0 and offset == 0.0), unit=s.unit or "", choices=choices, signal=s,
    )


def _fmt(x: float) -> str:
    return f"{x:g}" if abs(x) < 1e6 else f"{x:.0f}"
