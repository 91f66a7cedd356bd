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

from can_dbc.e2e import E2E_SIGNALS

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
    """A message of the DBC with its payload signals (everything except COUNTER and CRC)."""

    name: str
    frame_id: int
    length: int
    message: Message
    payload: tuple[SignalSpec, ...]

    @cached_property
    def payload_names(self) -> frozenset[str]:
        return frozenset(s.name for s in self.payload)


def message_spec(message: Message) -> MessageSpec:
    """Build the spec of one DBC message; ``ValueError`` if it lacks COUNTER/CRC or a signal lacks bounds."""
    names = {s.name for s in message.signals}
    missing = E2E_SIGNALS - names
    if missing:
        raise ValueError(f"DBC message {message.name} lacks the E2E signals {sorted(missing)}")
    payload = tuple(_signal_spec(message.name, s) for s in message.signals if s.name not in E2E_SIGNALS)
    return MessageSpec(message.name, message.frame_id, message.length, message, payload)


def _signal_spec(message_name: str, s: Signal) -> SignalSpec:
    if s.minimum is None or s.maximum is None:
        raise ValueError(f"DBC signal {message_name}.{s.name} has no [min|max]")
    scale, offset = float(s.scale), float(s.offset)
    raw_min = math.ceil(round((s.minimum - offset) / scale, _RAW_BOUND_ROUNDING_DIGITS))
    raw_max = math.floor(round((s.maximum - offset) / scale, _RAW_BOUND_ROUNDING_DIGITS))
    choices = {int(k): str(v) for k, v in s.choices.items()} if s.choices else None
    return SignalSpec(
        name=s.name, minimum=float(s.minimum), maximum=float(s.maximum), raw_min=raw_min, raw_max=raw_max,
        is_integer=(scale == 1.0 and offset == 0.0), unit=s.unit or "", choices=choices, signal=s,
    )


def _fmt(x: float) -> str:
    return f"{x:g}" if abs(x) < 1e6 else f"{x:.0f}"
