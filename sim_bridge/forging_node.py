"""Another node on the bus, as an attacker plays it: it listens for the genuine frames of one message and
answers each with a forged one — the genuine counter + 1, so a receiver that only checks the sequence takes
it as the next frame, signals of its own, and a valid checksum (CAN has no authentication: the scheme is in
the DBC). The threat of docs/can_protocol.md's threat model, for the lockstep HIL (tests/runtime/
test_forging_node.py): with ESTOP_ACTIVE 0 it would suppress an operator's e-stop.
"""

from __future__ import annotations

import can

from can_dbc.packer import CanPacker
from can_dbc.parser import CanParser


class ForgingNode:
    """On ``channel`` (a python-can ``virtual`` bus of its own: what it sends, the others receive in order);
    ``db``: the built-in DBC. ``step`` sends the forgeries itself and returns no frames for the harness."""

    def __init__(self, db, channel: str, name: str, signals: dict) -> None:
        self._bus = can.Bus(interface="virtual", channel=channel)
        self._packer, self._parser = CanPacker(db), CanParser(db)
        self._name, self._signals = name, dict(signals)
        self._frame_id = db.get_message_by_name(name).frame_id
        self._modulo = self._parser.counter_modulo(name)
        self.active = False
        self.forged = 0

    def step(self, now_ns: int) -> list[can.Message]:
        """Answer each genuine frame received since the last step (none while not ``active``)."""
        while (msg := self._bus.recv(timeout=0.0)) is not None:
            if not self.active or msg.arbitration_id != self._frame_id:
                continue
            decoded = self._parser.decode(msg)
            if decoded.ok and decoded.counter is not None:
                self._bus.send(self._packer.pack(self._name, self._signals,
                                                 counter=(decoded.counter + 1) % self._modulo))
                self.forged += 1
        return []

    def close(self) -> None:
        self._bus.shutdown()
