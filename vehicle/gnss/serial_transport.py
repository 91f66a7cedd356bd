"""NMEA sentences from a serial port (pyserial): a receiver on RS-232 / USB, 8N1 at ``baudrate``.

``read`` returns what the port buffered, waiting at most ``timeout_s`` for the first byte; the framer
joins the pieces into sentences.
"""

from __future__ import annotations

import serial


class SerialTransport:
    def __init__(self, device: str, baudrate: int, timeout_s: float = 0.01):
        """Raises serial.SerialException (an OSError) if the port cannot be opened: at start-up."""
        self._port = serial.Serial(device, baudrate=baudrate, bytesize=serial.EIGHTBITS, parity=serial.PARITY_NONE,
                                   stopbits=serial.STOPBITS_ONE, timeout=timeout_s)

    def read(self) -> bytes:
        return self._port.read(max(1, self._port.in_waiting))

    def close(self) -> None:
        self._port.close()
