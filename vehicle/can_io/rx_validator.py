"""``RxValidator``: end-to-end checks of the received streams and their freshness.

Frames are the vehicle's (its DBC, through the signal map: can_dbc/vehicle_protocol.py; the built-in
protocol is the identity). On top of ``CanParser`` (id, length, checksum, value ranges) it checks each
vehicle stream's alive counter, where the message has one — a frame whose counter is not the previous
one + 1 (modulo the counter's range, 16 for 4 bits) is rejected as ``REPEATED_COUNTER`` or
``SKIPPED_COUNTER`` — converts the frame into the controller messages it completes
(can_dbc/signal_routes.py) and keeps the last of each with its receive time. The rejected frame's counter
is remembered, so after a lost frame the stream resynchronises on the next in-sequence frame (one extra
frame is dropped). The very first frame of a stream has nothing to compare with and is accepted.

A controller message is *fresh* while its last valid frame is at most ``timeout_cycles`` × its cycle time
on the vehicle old (VEHICLE_STATUS at 20 ms, 3 cycles: fresh up to and including 60 ms, stale after).
Every rejection is counted in ``rejections`` (by vehicle message); nothing here raises on bad frames.
"""

from __future__ import annotations

import enum
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field

import can

from can_dbc.parser import CanParser
from can_dbc.signal_routes import ReceiveRouter
from can_dbc.vehicle_protocol import VehicleProtocol, as_protocol

# Distinct unknown ids kept as separate rejection keys; beyond this they share one key, so a
# flood of random ids cannot grow the counter without bound in a long-running process.
MAX_UNKNOWN_ID_KEYS = 256
OTHER_UNKNOWN_ID_KEY = "other"


class RxValidator:
    """Validates frames for the controller messages ``names`` for one receiver. ``protocol``: the vehicle's
    (a ``VehicleProtocol``; the built-in DBC's ``Database`` stands for the built-in protocol)."""

    def __init__(self, protocol: VehicleProtocol, names: Iterable[str], timeout_cycles: int = 3) -> None:
        protocol = as_protocol(protocol)
        names = tuple(names)
        known = protocol.provides
        unknown = sorted(set(names) - known)
        if unknown:
            raise ValueError(f"RxValidator: unknown CAN message(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        if not names:
            raise ValueError("RxValidator: names must list at least one message")
        if isinstance(timeout_cycles, bool) or not isinstance(timeout_cycles, int) or timeout_cycles < 1:
            raise ValueError(f"RxValidator: timeout_cycles must be an integer >= 1, got {timeout_cycles!r}")
        self.protocol = protocol
        self._parser = CanParser(None, specs=protocol.vehicle_specs)
        self._names = frozenset(names)
        self.timeout_ns: dict[str, int] = {n: timeout_cycles * protocol.cycle_time_ns(n) for n in self._names}
        stream_timeout = {v: timeout_cycles * ns for v, ns in protocol.cycle_ns.items()}
        self._router = ReceiveRouter(protocol, self._names, stream_timeout)
        self._streams = self._router.streams
        self._last_counter: dict[str, int] = {}
        self._latest: dict[str, tuple[dict, int]] = {}
        self.rejections: Counter[tuple[str, str]] = Counter()
        self.accepted: Counter[str] = Counter()
        self._unknown_keys: set[str] = set()

    @property
    def names(self) -> frozenset[str]:
        """The messages this validator accepts."""
        return self._names

    def accept(self, msg: can.Message, now_ns: int) -> RxResult:
        """Judge one frame received at ``now_ns`` (monotonic ns); a valid frame becomes the message's latest."""
        name = self._parser.message_name(msg)
        if name is not None and name not in self._streams:
            return self._reject(name, RxResult(False, name, reason=RxReason.NOT_EXPECTED))
        decoded = self._parser.decode(msg)
        if not decoded.ok:
            key = decoded.name if decoded.name is not None else self._unknown_key(msg)
            return self._reject(key, RxResult(False, decoded.name, reason=RxReason[decoded.reason.name]))
        assert decoded.name is not None  # ok implies a name
        name, counter = decoded.name, decoded.counter
        if counter is not None:
            last = self._last_counter.get(name)
            self._last_counter[name] = counter
            if last is not None:
                step = (counter - last) % self._parser.counter_modulo(name)
                if step == 0:
                    return self._reject(name, RxResult(False, name, reason=RxReason.REPEATED_COUNTER, counter=counter))
                if step != 1:
                    return self._reject(name, RxResult(False, name, reason=RxReason.SKIPPED_COUNTER, counter=counter))
        messages = self._router.route(name, decoded.signals, counter, now_ns)
        if messages is None:
            return self._reject(name, RxResult(False, name, reason=RxReason.DECODE_ERROR))
        for cname, signals in messages:
            self._latest[cname] = (signals, now_ns)
            self.accepted[cname] += 1
        return RxResult(True, name, decoded.signals, RxReason.OK, counter, messages)

    def latest(self, name: str) -> tuple[dict, int] | None:
        """(signals, rx time ns) of ``name``'s last valid frame, however old; None before the first."""
        self._check_name(name)
        return self._latest.get(name)

    def age_ns(self, name: str, now_ns: int) -> int | None:
        """How long ago ``name``'s last valid frame arrived; None before the first."""
        self._check_name(name)
        entry = self._latest.get(name)
        return None if entry is None else now_ns - entry[1]

    def is_fresh(self, name: str, now_ns: int) -> bool:
        """Whether a valid frame of ``name`` arrived within its timeout (0 <= age <= timeout_ns).

        False before the first frame, and for an rx time in the future of ``now_ns`` (a clock mix-up
        must not read as fresh).
        """
        entry = self._latest.get(name)  # (read at 100 Hz for every required message: one lookup, not three)
        if entry is None:
            self._check_name(name)
            return False
        return 0 <= now_ns - entry[1] <= self.timeout_ns[name]

    def _check_name(self, name: str) -> None:
        if name not in self._names:
            raise KeyError(f"{name!r} is not validated here; names: {', '.join(sorted(self._names))}")

    def _reject(self, key: str, result: RxResult) -> RxResult:
        self.rejections[(key, result.reason.name)] += 1
        return result

    def _unknown_key(self, msg: can.Message) -> str:
        key = f"0x{msg.arbitration_id:08X}x" if msg.is_extended_id else f"0x{msg.arbitration_id:03X}"
        if msg.is_error_frame:
            key = "error_frame"
        if key in self._unknown_keys:
            return key
        if len(self._unknown_keys) >= MAX_UNKNOWN_ID_KEYS:
            return OTHER_UNKNOWN_ID_KEY
        self._unknown_keys.add(key)
        return key


class RxReason(enum.Enum):
    """Why a frame was rejected (``OK`` when accepted). The first five mirror ``can_dbc.parser.RejectReason``."""

    OK = "ok"
    UNKNOWN_ID = "unknown_id"
    BAD_LENGTH = "bad_length"
    BAD_CRC = "bad_crc"
    DECODE_ERROR = "decode_error"
    NOT_EXPECTED = "not_expected"  # a DBC message this receiver does not listen to (e.g. our own commands)
    REPEATED_COUNTER = "repeated_counter"  # same counter as the previous frame: a stuck sender
    SKIPPED_COUNTER = "skipped_counter"  # counter not previous + 1: frames lost or out of order


@dataclass(frozen=True, slots=True)
class RxResult:
    """One frame's verdict. ``name`` (the vehicle message) is None only for ``UNKNOWN_ID``; ``signals`` (the
    vehicle's values) is empty and ``counter`` None unless the frame passed the checksum (``counter`` is set
    for counter rejections too, None for a message without one). ``messages``: the controller messages the
    frame completed, ((name, signals), ...) — under the built-in protocol the frame itself."""

    ok: bool
    name: str | None
    signals: dict = field(default_factory=dict)
    reason: RxReason = RxReason.OK
    counter: int | None = None
    messages: tuple = ()
