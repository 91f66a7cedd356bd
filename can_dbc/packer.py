"""``CanPacker``: signal values -> a protected ``can.Message`` (like opendbc's CANPacker).

The packer owns the end-to-end fields: it fills each message's alive counter from its own rolling
counter (+1 modulo the counter field's width) and its checksum over the finished frame, as the message's
``MessageProtection`` names them (can_dbc/protection.py; default: the built-in protocol's COUNTER and
CRC-8 SAE J1850 ``CRC`` on every message). Callers give only payload signals. Every value is checked
against the DBC before anything is encoded, so a bad value never reaches the bus: it raises
``ValueError`` naming the message, the signal and the accepted range. 29-bit messages are sent as
extended frames. The bytes are packed through the message's layout compiled from cantools
(can_dbc/compiled_codec.py): cantools' encode, in shifts and masks.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import can
from cantools.database.can import Database

from can_dbc.compiled_codec import CompiledMessage
from can_dbc.protected_layout import protected_layout
from can_dbc.protection import MessageProtection
from can_dbc.signal_spec import MessageSpec, SignalSpec, message_spec

BUILTIN_PROTECTION = MessageProtection()
# The built-in protocol's safety messages carry an authenticator's fields (used with a key: can_dbc/secoc.py);
# can_dbc/maps/builtin.toml says the same for the built-in configuration
BUILTIN_AUTHENTICATED = MessageProtection(freshness_signal="FRESHNESS", mac_signal="MAC")
BUILTIN_PROTECTIONS = {"ESTOP": BUILTIN_AUTHENTICATED, "OPERATOR_REQUEST": BUILTIN_AUTHENTICATED}


def message_specs(db: Database, protections: Mapping[str, MessageProtection] | None) -> dict[str, MessageSpec]:
    """Every message's spec. ``protections``: per message name (a message not named has no counter and no
    checksum); None: the built-in protocol's protection on every message (BUILTIN_PROTECTIONS)."""
    specs = {}
    for m in db.messages:
        protection = BUILTIN_PROTECTIONS.get(m.name, BUILTIN_PROTECTION) if protections is None \
            else protections.get(m.name, _NONE)
        specs[m.name] = message_spec(m, protected_layout(m, protection))
    return specs


_NONE = MessageProtection(scheme="none", counter_signal=None, checksum_signal=None)


class CanPacker:
    """Encodes messages of ``db``; one rolling counter per message name (first frame: 0)."""

    def __init__(self, db: Database | None, protections: Mapping[str, MessageProtection] | None = None,
                 specs: Mapping[str, MessageSpec] | None = None, authenticator=None) -> None:
        """``specs``: exactly these message specs instead of every message of ``db`` (a checked protocol's).
        ``authenticator``: a ``can_dbc.secoc.Authenticator`` that signs the messages it covers (their freshness
        and MAC fields, before the checksum); None: those fields are sent as 0."""
        self._specs: dict[str, MessageSpec] = dict(specs) if specs is not None else message_specs(db, protections)
        self._counters: dict[str, int] = {}
        self._compiled: dict[str, CompiledMessage] = {}  # each message's layout, compiled at its first pack
        self.authenticator = authenticator

    def spec(self, name: str) -> MessageSpec:
        spec = self._specs.get(name)
        if spec is None:
            raise ValueError(f"unknown CAN message {name!r}; known: {', '.join(sorted(self._specs))}")
        return spec

    def pack(self, name: str, signals: Mapping[str, object], counter: int | None = None,
             timestamp_s: float | None = None) -> can.Message:
        """Encode message ``name`` with every payload signal given in ``signals``.

        Values are physical (scaled, SI units) numbers, or the value-table names of enumerated
        signals (``"ACTIVE"``; IntEnum members work too). ``counter=None`` takes the message's next
        rolling value (+1 mod the counter's range per call); an explicit ``counter`` is used instead and
        the rolling counter continues from it (so GNSS_LATITUDE and GNSS_LONGITUDE of one fix can share
        a value); a message without a counter ignores it. ``timestamp_s=None`` leaves the message
        timestamp at 0.0 (the bus stamps it). The counter advances only when the frame is built: a
        rejected call changes nothing.
        """
        spec = self.spec(name)
        layout = spec.layout
        if type(signals) is not dict and not isinstance(signals, Mapping):  # (a dict skips the ABC check)
            raise ValueError(f"{name}: signals must be a mapping of signal name to value, got {type(signals).__name__}")
        e2e = layout.e2e_names.intersection(signals)
        if e2e:
            raise ValueError(f"{name}: {', '.join(sorted(e2e))} are filled by the packer (use counter=)")
        unknown = set(signals) - spec.payload_names
        if unknown:
            raise ValueError(f"{name}: unknown signal(s) {', '.join(sorted(map(str, unknown)))}; "
                             f"signals: {', '.join(s.name for s in spec.payload)}")
        missing = spec.payload_names - set(signals)
        if missing:
            raise ValueError(f"{name}: missing signal(s) {', '.join(sorted(missing))}")
        values: dict[str, int | float] = {s.name: checked_value(name, s, signals[s.name]) for s in spec.payload}
        for e2e_name in layout.e2e_names:
            values[e2e_name] = 0
        value = None
        if layout.counter is not None:
            modulo = layout.counter.modulo
            if counter is None:
                last = self._counters.get(name)
                value = 0 if last is None else (last + 1) % modulo
            else:
                if isinstance(counter, bool) or not isinstance(counter, numbers.Integral) or not 0 <= counter < modulo:
                    raise ValueError(f"{name}: counter must be an integer in [0, {modulo - 1}], got {counter!r}")
                value = int(counter)
            values[layout.counter.name] = value
        compiled = self._compiled.get(name)
        if compiled is None:
            compiled = self._compiled[name] = CompiledMessage(spec.message)
        data = bytearray(compiled.encode(values))
        if self.authenticator is not None and self.authenticator.covers(name):
            self.authenticator.sign(name, spec.frame_id, data)
        layout.seal(spec.frame_id, data)
        if value is not None:
            self._counters[name] = value
        return can.Message(arbitration_id=spec.frame_id, data=data, is_extended_id=spec.is_extended, dlc=spec.length,
                           timestamp=0.0 if timestamp_s is None else float(timestamp_s))

    def last_counter(self, name: str) -> int | None:
        """The counter of the last frame packed for ``name``; None before the first (or without a counter)."""
        return self._counters.get(name)


def checked_value(message: str, spec: SignalSpec, value: object) -> int | float:
    """The value to encode, or ``ValueError`` naming message, signal and the accepted range."""
    plain = type(value) is float or type(value) is int  # the usual case, without the numbers.Real ABC check
    if spec.choices is not None:
        if plain and float(value).is_integer() and int(value) in spec.choices:
            return int(value)
        return _checked_choice(message, spec, value)
    if not plain and (isinstance(value, bool) or not isinstance(value, numbers.Real)):
        raise ValueError(f"{message}.{spec.name} must be a number in {spec.describe_range()}, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{message}.{spec.name} = {value!r} is not finite; range {spec.describe_range()}")
    if not spec.minimum <= x <= spec.maximum:
        raise ValueError(f"{message}.{spec.name} = {value!r} is outside the DBC range {spec.describe_range()}")
    if spec.is_integer:
        if not x.is_integer():
            raise ValueError(f"{message}.{spec.name} = {value!r} must be an integer in {spec.describe_range()}")
        return int(x)
    return x


def _checked_choice(message: str, spec: SignalSpec, value: object) -> int:
    """An enumerated signal's number from its label, a number or an IntEnum; ``ValueError`` otherwise."""
    where = f"{message}.{spec.name}"
    if isinstance(value, str):
        for number, label in spec.choices.items():
            if label == value:
                return number
        raise ValueError(f"{where} = {value!r} is not {spec.describe_range()}")
    if isinstance(value, numbers.Real) and float(value).is_integer() and int(value) in spec.choices:
        return int(value)
    raise ValueError(f"{where} = {value!r} is not {spec.describe_range()}")
