"""``CanTransmitter``: the only way frames leave the controller, through an id allow-list.

The controller may send only the messages the protocol gives it (built-in: TRACK_SPEED_CMD 0x100 and
CONTROLLER_HEARTBEAT 0x101 for ``CONTROLLER``; a vehicle's own: the vehicle messages the signal map sends
them on, 11- or 29-bit); any other id — a bug, a replayed log — is refused and counted, never sent. Bus errors (``can.CanError``: buffer full, bus-off, interface down) are
counted instead of raised, so the control loop keeps running and its watchdog can see them.
Frames are sent one by one each cycle by the loop: the kernel's cyclic send
(``bus.send_periodic``) is never used, because it would keep commanding the vehicle after the
control loop stopped.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection

import can
from cantools.database.can import Database

from can_dbc.e2e import MAX_STANDARD_ID
from can_dbc.vehicle_protocol import VehicleProtocol

MAX_EXTENDED_ID = 0x1FFFFFFF

# A blocked transmit queue (no ACK: the ECU unplugged) must not stall a 100 Hz loop.
DEFAULT_SEND_TIMEOUT_S = 0.002


def allowed_ids_for_sender(db: Database | VehicleProtocol, node: str = "CONTROLLER"):
    """What ``node`` may send: for a ``VehicleProtocol`` the (id, extended) of the vehicle messages its sent
    controller messages map onto; for a DBC the 11-bit ids of the messages whose senders include ``node``
    (``ValueError`` for an unknown node)."""
    if isinstance(db, VehicleProtocol):
        return db.sent_frames()
    nodes = {n.name for n in db.nodes}
    if node not in nodes:
        raise ValueError(f"unknown DBC node {node!r}; nodes: {', '.join(sorted(nodes))}")
    return frozenset(m.frame_id for m in db.messages if node in m.senders and not m.is_extended_frame)


class CanTransmitter:
    """Sends allow-listed standard data frames on ``bus`` (which it does not own or shut down).

    ``allowed_ids``: 11-bit ids, or (id, extended) pairs for 29-bit ones. Counters: ``sent`` (frames
    handed to the bus), ``refused`` (not allow-listed, remote or error frame; per id in ``refused_ids``),
    ``bus_errors`` (``can.CanError`` from ``bus.send``; the last one's text in ``last_error``, None before any).
    """

    def __init__(self, bus: can.BusABC, allowed_ids: Collection[int] | Collection[tuple[int, bool]],
                 send_timeout_s: float = DEFAULT_SEND_TIMEOUT_S) -> None:
        pairs = frozenset(i if isinstance(i, tuple) else (i, False) for i in allowed_ids)
        bad = sorted(str(p) for p in pairs if not _valid_pair(p))
        if bad:
            raise ValueError(f"CanTransmitter: allowed ids must be 11-bit ids or (29-bit id, True), got {bad}")
        ids = frozenset(i for i, ext in pairs if not ext)
        self._allowed = pairs
        if not send_timeout_s >= 0.0:
            raise ValueError(f"CanTransmitter: send_timeout_s must be >= 0, got {send_timeout_s!r}")
        self._bus = bus
        self.allowed_ids = ids
        self.send_timeout_s = float(send_timeout_s)
        self.sent = 0
        self.refused = 0
        self.refused_ids: Counter[int] = Counter()
        self.bus_errors = 0
        self.last_error: str | None = None

    def send(self, msg: can.Message) -> bool:
        """Send ``msg`` if allowed; True when the bus accepted it, False when refused or a bus error occurred."""
        if (msg.is_remote_frame or msg.is_error_frame
                or (msg.arbitration_id, bool(msg.is_extended_id)) not in self._allowed):
            self.refused += 1
            self.refused_ids[msg.arbitration_id] += 1
            return False
        try:
            self._bus.send(msg, timeout=self.send_timeout_s)
        except can.CanError as exc:
            self.bus_errors += 1
            self.last_error = str(exc)
            return False
        self.sent += 1
        return True


def _valid_pair(p) -> bool:
    if len(p) != 2 or not isinstance(p[1], bool) or isinstance(p[0], bool) or not isinstance(p[0], int):
        return False
    return 0 <= p[0] <= (MAX_EXTENDED_ID if p[1] else MAX_STANDARD_ID)
