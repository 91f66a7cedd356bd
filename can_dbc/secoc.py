"""Authenticated messages in the manner of AUTOSAR SecOC: a truncated CMAC and freshness value per frame.

CAN has no authentication and a CRC keeps no one out (docs/can_protocol.md, threat model). For the messages
a forger must not fake — the e-stop, the operator's requests — the sender and the receiver share a 128-bit
key, and each frame carries:

- ``FRESHNESS``: the low bits (16 in the built-in DBC) of the sender's 64-bit freshness value, +1 per frame
  and never reused;
- ``MAC``: AES-CMAC-128 (``cryptography``) over the frame id (4 bytes big-endian), the frame with the MAC
  and checksum fields cleared, and the full freshness value (8 bytes big-endian), truncated to the MAC
  field's width (its first bits; 24 in the built-in DBC, as SecOC profiles truncate to 24–28 bits on
  classic CAN).

The sender writes both before the checksum is sealed (can_dbc/packer.py). The receiver rebuilds the full
value from the truncated bits as the smallest one above the last it accepted, and accepts the frame only if
the MAC verifies; then that value becomes the last. So a frame from a node without the key is refused, and
so is a recorded frame played back (its freshness is behind: rebuilt above the last, its MAC fails). To
synchronise — its first frame since the receiver started, or the first after the stream was silent beyond
its timeout (frames lost meanwhile) — the receiver tries ``SYNC_EPOCHS`` epochs of 2^16 values, at most once
per ``sync_interval_ns`` for each message, so a flood of forgeries costs one CMAC a frame (3.6 µs measured)
and one search (256 CMACs, ~1 ms) per interval.

Keys: a file holding 32 hexadecimal characters (16 bytes), readable by its owner and group only
(``load_key``). The sender's freshness must survive its restarts (persisted by the e-stop unit's firmware:
``start_freshness``) and stay below 2^24 for a receiver to synchronise — rekey before.

The receiver's state survives its restarts too (vehicle/can_io/secoc_freshness.py, ``[can]
secoc_freshness_file``): the last accepted full value of each message is written to a file at a bounded rate,
and a receiver started again resumes from it plus a margin (``resume``), above any value it may have accepted
after the last write; its first frame then searches the epochs *above* that value only. So a frame recorded
before the restart is refused after it as before it. What this does not stop: a node holding the key; a replay
of frames recorded before a start without the state file (the first start, or one after the operator removed
a corrupt file), once, while the receiver synchronises (the search from zero accepts any value the key signed).
"""

from __future__ import annotations

import stat
from collections.abc import Iterable
from pathlib import Path

from cryptography.hazmat.primitives.cmac import CMAC
from cryptography.hazmat.primitives.ciphers import algorithms

KEY_BYTES = 16
SYNC_EPOCHS = 256  # a receiver synchronises on any freshness value below 256 × 2^16 = 2^24 (9.7 days at 20 Hz)


class SecOcError(ValueError):
    """A key or configuration that cannot be used; the message names the file or the message."""


def load_key(path: str | Path) -> bytes:
    """The 16-byte key of ``path`` (32 hex characters, whitespace ignored). Refused, naming the file: missing,
    unreadable, readable by others (a key any account may read keeps no one out), or not 32 hex characters."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
        text = path.read_text(encoding="ascii")
    except FileNotFoundError:
        raise SecOcError(f"{path}: no such key file ([can] secoc_key_file)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SecOcError(f"{path}: cannot read the key file ({exc})") from None
    if mode & (stat.S_IROTH | stat.S_IWOTH):
        raise SecOcError(f"{path}: the key file is readable or writable by others (mode {stat.S_IMODE(mode):o}); "
                         f"chmod 0640 it")
    hex_text = "".join(text.split())
    try:
        key = bytes.fromhex(hex_text)
    except ValueError:
        raise SecOcError(f"{path}: the key must be {2 * KEY_BYTES} hexadecimal characters") from None
    if len(key) != KEY_BYTES:
        raise SecOcError(f"{path}: the key must be {2 * KEY_BYTES} hexadecimal characters ({KEY_BYTES} bytes), "
                         f"got {len(hex_text)}")
    return key


class Authenticator:
    """Signs (a sender) and verifies (a receiver) the frames of ``names`` under one key; each message keeps
    its own freshness value. ``layouts``: the messages' ``ProtectedLayout`` by name (their fields);
    ``sync_interval_ns``: how often, at most, a message not yet synchronised may cost a search."""

    def __init__(self, key: bytes, names: Iterable[str], layouts, sync_interval_ns: int = 100_000_000) -> None:
        if len(key) != KEY_BYTES:
            raise SecOcError(f"a SecOC key has {KEY_BYTES} bytes, got {len(key)}")
        self._key = bytes(key)
        self._layouts = {}
        for name in sorted(set(names)):
            layout = layouts.get(name)
            if layout is None or layout.mac is None or layout.freshness is None:
                raise SecOcError(f"{name}: cannot be authenticated — its protection names no freshness_signal and "
                                 f"mac_signal (the signal map's [vehicle_messages.{name}.protection])")
            self._layouts[name] = layout
        self.names = frozenset(self._layouts)
        self.sync_interval_ns = int(sync_interval_ns)
        self._sent: dict[str, int] = {}  # the sender's last freshness value, by message
        self._accepted: dict[str, int] = {}  # the receiver's last accepted one
        self._resumed: set[str] = set()  # resumed from a persisted value, no frame accepted since: search above it
        self._next_search_ns: dict[str, int] = {}
        self.resumed_from = "no persisted state: each message synchronises from zero"  # the log's words (resume)
        self.verified = 0
        self.refused = 0

    def covers(self, name: str) -> bool:
        return name in self._layouts

    def start_freshness(self, name: str, value: int) -> None:
        """A sender's freshness value to continue from (persisted across its restarts); the next frame has + 1."""
        self._sent[name] = int(value)

    def resume(self, accepted: dict[str, int], margin: int) -> None:
        """Continue a receiver from the last accepted values ``accepted`` persisted before its restart (by
        message; names it does not cover are ignored) plus ``margin``: every value up to ``accepted + margin``
        is refused from now on — those accepted after the last write before a kill included, as long as the
        margin exceeds how many can be accepted between two writes. The first frame of each resumed message
        searches SYNC_EPOCHS epochs above that value (the sender went on while the receiver was down)."""
        if isinstance(margin, bool) or not isinstance(margin, int) or margin < 0:
            raise SecOcError(f"a freshness margin is an integer >= 0, got {margin!r}")
        for name, value in accepted.items():
            if name in self._layouts:
                self._accepted[name] = int(value) + margin
                self._resumed.add(name)

    def accepted_freshness(self) -> dict[str, int]:
        """The last accepted full freshness value of each message that has accepted one (a copy, safe to take
        from another thread: the dict is copied in one step under the interpreter lock)."""
        return dict(self._accepted)

    def sent_freshness(self) -> dict[str, int]:
        """The last full freshness value sent of each message (a copy, as ``accepted_freshness``)."""
        return dict(self._sent)

    def sign(self, name: str, frame_id: int, data: bytearray) -> None:
        """Write the next freshness value's low bits and the MAC into ``data`` (its checksum not yet sealed)."""
        layout = self._layouts[name]
        freshness = self._sent.get(name, 0) + 1
        self._sent[name] = freshness
        layout.freshness.write(data, freshness)
        layout.mac.write(data, self._mac(layout, frame_id, data, freshness))

    def verify(self, name: str, frame_id: int, data: bytes, now_ns: int, silent: bool = False) -> bool:
        """Whether ``data`` carries a valid MAC for a freshness value above the last accepted; on success that
        value becomes the last. Not yet synchronised (the first frame since this receiver started) or
        ``silent`` (the stream was silent beyond its timeout) or resumed (``resume``, no frame accepted since):
        SYNC_EPOCHS epochs of 2^bits values are tried — above the last accepted where there is one — at most
        once per ``sync_interval_ns`` for the message (a frame in between is refused)."""
        layout = self._layouts[name]
        received, truncated, modulo = layout.mac.read(data), layout.freshness.read(data), layout.freshness.modulo
        last = self._accepted.get(name)
        epochs = 1
        if last is None or silent or name in self._resumed:
            if now_ns < self._next_search_ns.get(name, now_ns):
                self.refused += 1
                return False
            self._next_search_ns[name] = now_ns + self.sync_interval_ns
            epochs = SYNC_EPOCHS
        base = truncated if last is None else _next_above(last, truncated, modulo)
        for epoch in range(epochs):
            freshness = base + epoch * modulo
            if self._mac(layout, frame_id, data, freshness) == received:
                self._accepted[name] = freshness
                self._resumed.discard(name)
                self.verified += 1
                return True
        self.refused += 1
        return False

    def _mac(self, layout, frame_id: int, data: bytes | bytearray, freshness: int) -> int:
        cleared = bytearray(data)
        layout.mac.write(cleared, 0)
        if layout.checksum is not None:
            layout.checksum.write(cleared, 0)
        cmac = CMAC(algorithms.AES(self._key))
        cmac.update(frame_id.to_bytes(4, "big") + bytes(cleared) + freshness.to_bytes(8, "big"))
        return int.from_bytes(cmac.finalize(), "big") >> (128 - layout.mac.width)


def _next_above(last: int, truncated: int, modulo: int) -> int:
    """The smallest value above ``last`` whose low bits are ``truncated``."""
    value = (last & ~(modulo - 1)) | truncated
    return value if value > last else value + modulo


def protocol_authenticator(protocol, key: bytes, names: Iterable[str], sync_interval_ns: int | None = None):
    """An ``Authenticator`` for the vehicle messages ``names`` of ``protocol`` (a ``VehicleProtocol``); each must
    carry the fields (``SecOcError`` naming one that does not). ``sync_interval_ns`` default: the longest of
    their cycle times × 3, their freshness timeout."""
    layouts = {name: spec.layout for name, spec in protocol.vehicle_specs.items()}
    names = tuple(names)
    unknown = [n for n in names if n not in layouts]
    if unknown:
        raise SecOcError(f"[can] secoc_messages: {', '.join(unknown)} is not a message of this vehicle's protocol "
                         f"(messages: {', '.join(sorted(layouts))})")
    if sync_interval_ns is None:
        sync_interval_ns = 3 * max((protocol.cycle_ns.get(n, 100_000_000) for n in names), default=100_000_000)
    return Authenticator(key, names, layouts, sync_interval_ns)
