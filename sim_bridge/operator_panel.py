"""An operator panel on the bus, as the simulator plays it: the OPERATOR_REQUEST frame every 100 ms with
the button the operator holds (``held``; NONE when none is), counter and CRC filled by the packer.

A test or a HIL run presses a button by setting ``held`` and releases it by setting NONE; the controller
acts on the change (vehicle/runtime/operator_requests.py).
"""

from __future__ import annotations

import can

from can_dbc.signal_routes import ProtocolEncoder
from can_dbc.values import OperatorRequest
from can_dbc.vehicle_protocol import as_protocol


class OperatorPanel:
    """``db``: the vehicle's protocol (or the built-in DBC), whose map must carry OPERATOR_REQUEST."""

    def __init__(self, db, authenticator=None) -> None:
        """``authenticator``: signs its OPERATOR_REQUEST frames (can_dbc/secoc.py); None: sent unsigned."""
        protocol = as_protocol(db)
        self._encoder = ProtocolEncoder(protocol, authenticator=authenticator)
        self._period_ns = protocol.cycle_time_ns("OPERATOR_REQUEST")
        self._next_ns = 0
        self.held = OperatorRequest.NONE

    def step(self, now_ns: int) -> list[can.Message]:
        """The frame due at ``now_ns`` (none between its 100 ms slots)."""
        if now_ns < self._next_ns:
            return []
        self._next_ns = now_ns + self._period_ns
        return self._encoder.encode("OPERATOR_REQUEST", {"REQUEST": int(self.held)}, timestamp_s=now_ns / 1e9)
