"""``CanPacker``: signal values -> a protected ``can.Message`` (like opendbc's CANPacker).

The packer owns the end-to-end fields: it fills ``COUNTER`` from its own rolling counter per
message and ``CRC`` over the finished frame. Callers give only payload signals. Every value is
checked against the DBC before anything is encoded, so a bad value never reaches the bus: it
raises ``ValueError`` naming the message, the signal and the accepted range.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import can
from cantools.database.can import Database

from can_dbc.e2e import (
    COUNTER_MODULO,
    COUNTER_SIGNAL,
    CRC_BYTE,
    CRC_SIGNAL,
    E2E_SIGNALS,
    frame_crc,
    next_counter,
)
from can_dbc.signal_spec import MessageSpec, SignalSpec, message_spec


class CanPacker:
    """Encodes messages of ``db``; one rolling counter per message name (first frame: 0)."""

    def __init__(self, db: Database) -> None:
        self._specs: dict[str, MessageSpec] = {m.name: message_spec(m) for m in db.messages}
        self._counters: dict[str, int] = {}

    def pack(self, name: str, signals: Mapping[str, object], counter: int | None = None,
             timestamp_s: float | None = None) -> can.Message:
        """Encode message ``name`` with every payload signal given in ``signals``.

        Values are physical (scaled, SI units) numbers, or the value-table names of enumerated
        signals (``"ACTIVE"``; IntEnum members work too). ``counter=None`` takes the message's next
        rolling value (+1 mod 16 per call); an explicit ``counter`` (0–15) is used instead and the
        rolling counter continues from it (so GNSS_LATITUDE and GNSS_LONGITUDE of one fix can share
        a value). ``timestamp_s=None`` leaves the message timestamp at 0.0 (the bus stamps it).
        The counter advances only when the frame is built: a rejected call changes nothing.
        """
        spec = self._specs.get(name)
        if spec is None:
            raise ValueError(f"unknown CAN message {name!r}; known: {', '.join(sorted(self._specs))}")
        if not isinstance(signals, Mapping):
            raise ValueError(f"{name}: signals must be a mapping of signal name to value, got {type(signals).__name__}")
        e2e = E2E_SIGNALS.intersection(signals)
        if e2e:
            raise ValueError(f"{name}: {', '.join(sorted(e2e))} are filled by the packer (use counter=)")
        unknown = set(signals) - spec.payload_names
        if unknown:
            raise ValueError(f"{name}: unknown signal(s) {', '.join(sorted(map(str, unknown)))}; "
                             f"signals: {', '.join(s.name for s in spec.payload)}")
        missing = spec.payload_names - set(signals)
        if missing:
            raise ValueError(f"{name}: missing signal(s) {', '.join(sorted(missing))}")
        values: dict[str, int | float] = {s.name: _checked(name, s, signals[s.name]) for s in spec.payload}

        if counter is None:
            last = self._counters.get(name)
            value = 0 if last is None else next_counter(last)
        else:
            if isinstance(counter, bool) or not isinstance(counter, numbers.Integral) \
                    or not 0 <= counter < COUNTER_MODULO:
                raise ValueError(f"{name}: counter must be an integer in [0, 15], got {counter!r}")
            value = int(counter)
        values[COUNTER_SIGNAL] = value
        values[CRC_SIGNAL] = 0
        data = bytearray(spec.message.encode(values, scaling=True, padding=False, strict=False))
        data[CRC_BYTE] = frame_crc(spec.frame_id, data)
        self._counters[name] = value
        return can.Message(arbitration_id=spec.frame_id, data=data, is_extended_id=False, dlc=spec.length,
                           timestamp=0.0 if timestamp_s is None else float(timestamp_s))

    def last_counter(self, name: str) -> int | None:
        """The counter of the last frame packed for ``name``; None before the first."""
        return self._counters.get(name)


def _checked(message: str, spec: SignalSpec, value: object) -> int | float:
    """The value to encode, or ``ValueError`` naming message, signal and the accepted range."""
    where = f"{message}.{spec.name}"
    if spec.choices is not None:
        if isinstance(value, str):
            for number, label in spec.choices.items():
                if label == value:
                    return number
            raise ValueError(f"{where} = {value!r} is not {spec.describe_range()}")
        if isinstance(value, numbers.Real) and float(value).is_integer() and int(value) in spec.choices:
            return int(value)
        raise ValueError(f"{where} = {value!r} is not {spec.describe_range()}")
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{where} must be a number in {spec.describe_range()}, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{where} = {value!r} is not finite; range {spec.describe_range()}")
    if not spec.minimum <= x <= spec.maximum:
        raise ValueError(f"{where} = {value!r} is outside the DBC range {spec.describe_range()}")
    if spec.is_integer:
        if not x.is_integer():
            raise ValueError(f"{where} = {value!r} must be an integer in {spec.describe_range()}")
        return int(x)
    return x
