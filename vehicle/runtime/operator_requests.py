"""Operator requests — engage, disengage, e-stop reset — from wherever an operator makes them, to the gate.

Two sources reach the control loop: ``OPERATOR_REQUEST`` frames on CAN (an operator panel or a remote
e-stop box: the button held, sent every 100 ms) and the local control socket of the running service
(``offroad ctl``, vehicle/service/control_socket.py). A CAN request is a *change* of the held button to
ENGAGE, DISENGAGE or RESET_ESTOP; the first frame after the panel powers up is no change (a button held
at power-up requests nothing), and a held button repeats nothing. A socket request is one request.

Each request is answered: the loop resolves its ticket after the gate's step with what the gate did —
the transition it made, or why it refused (the gate names every failed precondition) — so the operator
who asked hears the outcome, and every request, refusal and transition goes to /safety/events.
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass, field

from can_dbc.values import OperatorRequest
from vehicle.safety.gate_types import GateOutput, GateState

CAN_SOURCE = "CAN OPERATOR_REQUEST"
SOCKET_SOURCE = "control socket"
MAX_PENDING = 16  # requests waiting for the next cycle; a flood beyond this is refused, not queued


@dataclass
class RequestTicket:
    """One request and, once the loop has acted on it, its outcome."""

    kind: OperatorRequest
    source: str
    accepted: bool = False
    outcome: str = ""
    done: threading.Event = field(default_factory=threading.Event)

    def resolve(self, accepted: bool, outcome: str) -> None:
        self.accepted, self.outcome = accepted, outcome
        self.done.set()

    def wait(self, timeout_s: float) -> bool:
        """Whether the loop acted on it within ``timeout_s``."""
        return self.done.wait(timeout_s)


class OperatorRequests:
    """The mailbox between the request sources (other threads) and the control loop."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._pending: deque[RequestTicket] = deque()
        self.refused_full = 0

    def post(self, kind: OperatorRequest, source: str = SOCKET_SOURCE) -> RequestTicket:
        ticket = RequestTicket(OperatorRequest(kind), source)
        with self._lock:
            if len(self._pending) >= MAX_PENDING:
                self.refused_full += 1
                ticket.resolve(False, f"refused: {MAX_PENDING} requests already wait for the control loop")
                return ticket
            self._pending.append(ticket)
        return ticket

    def take(self) -> list[RequestTicket]:
        with self._lock:
            taken = list(self._pending)
            self._pending.clear()
        return taken


class PanelEdges:
    """The changes of the panel's held button: ``step(request)`` -> the request made now, or None."""

    def __init__(self) -> None:
        self._held: OperatorRequest | None = None  # None: no frame yet (the first one is no change)

    def step(self, held: int) -> OperatorRequest | None:
        try:
            now = OperatorRequest(int(held))
        except ValueError:
            return None  # the parser has range-checked it; nothing else can arrive
        before, self._held = self._held, now
        if before is None or now == before or now == OperatorRequest.NONE:
            return None
        return now


def outcome_of(ticket: RequestTicket, before: GateState, out: GateOutput) -> tuple[bool, str]:
    """(accepted, words) for ``ticket`` from the gate's state before the step and its output."""
    transitions = [d for n, d in out.events if n == "transition"]
    kind = ticket.kind
    if kind == OperatorRequest.ENGAGE:
        if out.state == GateState.ENGAGED and before != GateState.ENGAGED:
            return True, "engaged"
        refused = [d for n, d in out.events if n == "engage_refused"]
        if refused:
            return False, "engage refused: " + "; ".join(refused)
        if before == GateState.ENGAGED:
            return True, "already engaged"
        return False, f"engage refused: the gate is {out.state.name}" + (
            " (an operator reset leaves ESTOP first)" if out.state == GateState.ESTOP else "")
    if kind == OperatorRequest.DISENGAGE:
        if any(t.endswith("operator disengage") for t in transitions):
            return True, "disengaging: soft stop to standstill"
        return False, f"nothing to disengage: the gate is {out.state.name}"
    if kind == OperatorRequest.RESET_ESTOP:
        if any(t.endswith("reset by the operator") for t in transitions):
            return True, "e-stop reset: DISENGAGED"
        refused = [d for n, d in out.events if n == "estop_reset_refused"]
        if refused:
            return False, "e-stop reset refused: " + "; ".join(refused)
        return False, f"nothing to reset: the gate is {out.state.name}"
    return False, f"unknown request {kind!r}"
