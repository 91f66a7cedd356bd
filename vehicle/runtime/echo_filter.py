"""Drop our own frames coming back from the bus (udp_multicast loops every datagram back to its sender).

A real CAN controller does not hand a node its own frames unless asked to; python-can's
``udp_multicast`` interface always does (its ``receive_own_messages`` cannot be turned off, and the
multicast loopback is what lets two processes on one host hear each other). This proxy remembers
what it sent in the last ``window_ns`` and drops the first received frame with the same id and
payload — unique, since every frame carries an alive counter and a CRC. Everything else passes.
"""

from __future__ import annotations

import threading
import time
from collections import deque

import can


class EchoSuppressingBus:
    def __init__(self, bus: can.BusABC, window_ns: int = 200_000_000, clock=time.monotonic_ns):
        self._bus = bus
        self._sent: deque[tuple[int, int, bytes]] = deque()
        self._lock = threading.Lock()
        self._window_ns = window_ns
        self._clock = clock
        self.echoes_dropped = 0

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        entry = (self._clock(), msg.arbitration_id, bytes(msg.data))
        with self._lock:  # before sending: the receive thread may see the echo before send() returns
            self._sent.append(entry)
        try:
            self._bus.send(msg, timeout=timeout)
        except BaseException:
            with self._lock:
                if entry in self._sent:
                    self._sent.remove(entry)
            raise

    def recv(self, timeout: float | None = None) -> can.Message | None:
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
            msg = self._bus.recv(timeout=remaining)  # past the deadline this only polls what is queued
            if msg is None or not self._is_echo(msg):
                return msg

    def _is_echo(self, msg: can.Message) -> bool:
        key = (msg.arbitration_id, bytes(msg.data))
        now = self._clock()
        with self._lock:
            while self._sent and now - self._sent[0][0] > self._window_ns:
                self._sent.popleft()
            for i, (_, ident, data) in enumerate(self._sent):
                if (ident, data) == key:
                    del self._sent[i]
                    self.echoes_dropped += 1
                    return True
        return False

    def shutdown(self) -> None:
        self._bus.shutdown()

    def __getattr__(self, name):
        return getattr(self._bus, name)
