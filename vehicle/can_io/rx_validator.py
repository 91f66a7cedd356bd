"""``RxValidator``: end-to-end checks of the received streams, their integrity and their freshness.

Frames are the vehicle's (its DBC, through the signal map: can_dbc/vehicle_protocol.py; the built-in
protocol is the identity). On top of ``CanParser`` (id, length, checksum, value ranges) it checks each
vehicle stream's alive counter, where the message has one, as AUTOSAR E2E does (a "MaxDeltaCounter"):

- the previous counter + 1 … + ``max_delta`` (modulo the counter's range, 16 for 4 bits): accepted; the
  frames in between were lost and are counted in ``lost_frames`` — a lost frame costs that frame alone;
- the same counter with the same bytes: ``REPEATED_COUNTER`` (a duplicate, or a stuck sender);
- the same counter with other bytes, or a counter 1 … ``max_delta`` *behind*: ``TWO_SENDERS`` — one node's
  frames reach the bus in order, so a second node sends this id (a forger answering each genuine frame
  with counter + 1, say), or the sender restarted. Latched in ``integrity_faults`` until ``clear_integrity``
  (an operator's e-stop reset): CAN has no authentication, so the stream cannot be trusted again by itself;
- any other step: ``SKIPPED_COUNTER``; the stream resynchronises on the rejected frame's counter.

A stream that keeps being rejected is a fault too, while it lasts: ``RATE_FAULT_REJECTED`` or more of its
last ``RATE_WINDOW_FRAMES`` frames (10 of 50: 20 %). The first frame of a stream has nothing to compare
with and is accepted, and so is the first after a silence longer than the stream's timeout. Each frame
completes the controller messages it feeds (can_dbc/signal_routes.py);
the last of each is kept with its receive time.

Where an ``authenticator`` covers a message (can_dbc/secoc.py, ``[can] secoc_key_file``), a frame whose
MAC does not verify is rejected as ``AUTH_FAILED`` before its counter is looked at, so a forgery moves no
state; it counts towards the stream's rejection rate.

A controller message is *fresh* while its last valid frame is at most ``timeout_cycles`` × its cycle time
on the vehicle old (VEHICLE_STATUS at 20 ms, 3 cycles: fresh up to and including 60 ms, stale after).
Every rejection is counted in ``rejections`` (by vehicle message); nothing here raises on bad frames.
"""

from __future__ import annotations

import enum
from collections import Counter, deque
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
MAX_DELTA_COUNTER = 3  # up to 2 frames lost between two accepted ones (capped below half the counter's range)
RATE_WINDOW_FRAMES = 50
RATE_FAULT_REJECTED = 10
NO_TIMEOUT_NS = 2**62  # a message without a cycle time: its counter is judged however long the silence


class RxValidator:
    """Validates frames for the controller messages ``names`` for one receiver. ``protocol``: the vehicle's
    (a ``VehicleProtocol``; the built-in DBC's ``Database`` stands for the built-in protocol)."""

    def __init__(self, protocol: VehicleProtocol, names: Iterable[str], timeout_cycles: int = 3,
                 max_delta: int = MAX_DELTA_COUNTER, authenticator=None) -> None:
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
        if isinstance(max_delta, bool) or not isinstance(max_delta, int) or max_delta < 1:
            raise ValueError(f"RxValidator: max_delta must be an integer >= 1, got {max_delta!r}")
        self.protocol = protocol
        self.max_delta = max_delta
        self.authenticator = authenticator  # can_dbc.secoc.Authenticator: the messages it covers must verify
        self._parser = CanParser(None, specs=protocol.vehicle_specs)
        self._names = frozenset(names)
        self.timeout_ns: dict[str, int] = {n: timeout_cycles * protocol.cycle_time_ns(n) for n in self._names}
        stream_timeout = {v: timeout_cycles * ns for v, ns in protocol.cycle_ns.items()}
        self._stream_timeout_ns = stream_timeout
        self._router = ReceiveRouter(protocol, self._names, stream_timeout)
        self._streams = self._router.streams
        self._last_counter: dict[str, int] = {}
        self._last_data: dict[str, bytes] = {}  # the bytes of each stream's last frame that passed its checksum
        self._last_seen_ns: dict[str, int] = {}  # and when it came
        self._recent: dict[str, _Window] = {}  # each stream's last RATE_WINDOW_FRAMES verdicts
        self._two_senders: dict[str, str] = {}  # latched, by vehicle message: what was seen
        self.lost_frames: Counter[str] = Counter()  # frames missing between accepted ones, by vehicle message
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
        auth = self.authenticator
        if auth is not None and auth.covers(name):
            seen = self._last_seen_ns.get(name)
            silent = seen is not None and now_ns - seen > self._stream_timeout_ns.get(name, NO_TIMEOUT_NS)
            if not auth.verify(name, msg.arbitration_id, bytes(msg.data), now_ns, silent):
                return self._reject(name, RxResult(False, name, reason=RxReason.AUTH_FAILED, counter=counter))
        if counter is not None:
            verdict = self._judge_counter(name, counter, bytes(msg.data), now_ns)
            if verdict is not None:
                return self._reject(name, RxResult(False, name, reason=verdict, counter=counter))
        messages = self._router.route(name, decoded.signals, counter, now_ns)
        if messages is None:
            return self._reject(name, RxResult(False, name, reason=RxReason.DECODE_ERROR))
        for cname, signals in messages:
            self._latest[cname] = (signals, now_ns)
            self.accepted[cname] += 1
        self._window(name).append(False)
        return RxResult(True, name, decoded.signals, RxReason.OK, counter, messages)

    def _judge_counter(self, name: str, counter: int, data: bytes, now_ns: int) -> RxReason | None:
        """None: in sequence (possibly after lost frames, counted); else why the frame is rejected. After a
        silence longer than the stream's timeout the counter says nothing (it may have wrapped any number of
        times): the frame starts the stream again, as its first did."""
        last, last_data, seen = self._last_counter.get(name), self._last_data.get(name), self._last_seen_ns.get(name)
        self._last_counter[name], self._last_data[name], self._last_seen_ns[name] = counter, data, now_ns
        if last is None or now_ns - seen > self._stream_timeout_ns.get(name, NO_TIMEOUT_NS):
            return None
        modulo = self._parser.counter_modulo(name)
        delta = max(1, min(self.max_delta, (modulo - 1) // 2))
        step = (counter - last) % modulo
        if 1 <= step <= delta:
            self.lost_frames[name] += step - 1
            return None
        if step == 0 and data == last_data:
            return RxReason.REPEATED_COUNTER
        if step == 0 or step >= modulo - delta:
            if name not in self._two_senders:
                self._two_senders[name] = (
                    f"{name}: counter {counter} with other bytes than the last frame's" if step == 0 else
                    f"{name}: counter went back from {last} to {counter}") + \
                    " — a second sender on its id, or the sender restarted"
            return RxReason.TWO_SENDERS
        return RxReason.SKIPPED_COUNTER

    def integrity_faults(self) -> dict[str, str]:
        """The vehicle messages whose stream cannot be trusted, with why: a second sender seen (latched), or
        RATE_FAULT_REJECTED of the last RATE_WINDOW_FRAMES frames rejected (while it lasts)."""
        faults = dict(self._two_senders) if self._two_senders else {}
        for name, recent in self._recent.items():
            if recent.rejected >= RATE_FAULT_REJECTED and name not in faults:
                faults[name] = f"{name}: {recent.rejected} of its last {len(recent.verdicts)} frames rejected"
        return faults

    def clear_integrity(self) -> None:
        """Forget the latched second-sender faults (an operator acknowledged them with an e-stop reset); a
        sender still there is found again at its next conflicting frame."""
        self._two_senders.clear()

    def _window(self, name: str) -> _Window:
        recent = self._recent.get(name)
        if recent is None:
            recent = self._recent[name] = _Window()
        return recent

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
        if result.name is not None and result.name in self._streams and result.reason is not RxReason.NOT_EXPECTED:
            self._window(result.name).append(True)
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


class _Window:
    """A stream's last RATE_WINDOW_FRAMES verdicts and how many of them were rejections, kept as they come
    (read every cycle: no sum over the window)."""

    __slots__ = ("verdicts", "rejected")

    def __init__(self) -> None:
        self.verdicts: deque[bool] = deque()
        self.rejected = 0

    def append(self, rejected: bool) -> None:
        if len(self.verdicts) == RATE_WINDOW_FRAMES:
            self.rejected -= self.verdicts.popleft()
        self.verdicts.append(rejected)
        self.rejected += rejected


class RxReason(enum.Enum):
    """Why a frame was rejected (``OK`` when accepted). The first five mirror ``can_dbc.parser.RejectReason``."""

    OK = "ok"
    UNKNOWN_ID = "unknown_id"
    BAD_LENGTH = "bad_length"
    BAD_CRC = "bad_crc"
    DECODE_ERROR = "decode_error"
    NOT_EXPECTED = "not_expected"  # a DBC message this receiver does not listen to (e.g. our own commands)
    REPEATED_COUNTER = "repeated_counter"  # same counter and bytes as the previous frame: a duplicate, a stuck sender
    SKIPPED_COUNTER = "skipped_counter"  # counter more than max_delta ahead: many frames lost, or a sender reset
    TWO_SENDERS = "two_senders"  # same counter with other bytes, or a counter behind: a second node on the id
    AUTH_FAILED = "auth_failed"  # an authenticated message whose MAC does not verify (can_dbc/secoc.py)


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
