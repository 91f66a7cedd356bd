"""NMEA sentences from UDP datagrams (NMEA over IP: a receiver, or a GNSS/INS unit, sending to a port).

Bound to ``host:port`` (loopback by default, NmeaConfig.bind_host; port 0 picks a free one, see ``.port``).
A datagram may hold several sentences or part of one: the framer after it does not care.
"""

from __future__ import annotations

import socket

MAX_DATAGRAM = 65_535


class UdpTransport:
    def __init__(self, host: str, port: int, timeout_s: float = 0.01):
        """Raises OSError if the address cannot be bound: at start-up, before anything moves."""
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind((host, port))
        except OSError:
            self._socket.close()
            raise
        self._socket.settimeout(timeout_s)
        self.host, self.port = self._socket.getsockname()[:2]

    def read(self) -> bytes:
        try:
            return self._socket.recv(MAX_DATAGRAM)
        except socket.timeout:
            return b""

    def close(self) -> None:
        self._socket.close()
