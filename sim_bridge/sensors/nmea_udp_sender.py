"""The simulated GNSS receiver's NMEA 0183 output over UDP: each epoch (GGA, RMC, VTG, GST) as one datagram to
``host:port`` — what a receiver's Ethernet output sends to a controller with ``[nmea] source = "udp"``.

UTC of an epoch: ``start_utc`` (default: the wall clock when bound) plus the measurement's simulated stamp.
Loopback only in this project's uses (``offroad vehicle-sim --nmea-port``).
"""

from __future__ import annotations

import datetime
import socket

from sim_bridge.sensors.gnss import GnssMeasurement
from sim_bridge.sensors.nmea_sentences import epoch_from_measurement, epoch_sentences
from vehicle.gnss.grid_north import GridNorth


class NmeaUdpSender:
    def __init__(self, host: str, port: int, start_utc: datetime.datetime | None = None) -> None:
        if not 0 < port < 65536:
            raise ValueError(f"NMEA port must be in [1, 65535], got {port}")
        self.address = (host, port)
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._start_utc = start_utc
        self._north: GridNorth | None = None
        self.epochs_sent = 0

    def bind(self, frame) -> None:
        """The world frame the measurements' grid north is taken in (the simulated vehicle's)."""
        self._north = GridNorth(frame)
        if self._start_utc is None:
            self._start_utc = datetime.datetime.now(datetime.timezone.utc)

    def send(self, m: GnssMeasurement) -> int:
        """Send one epoch; the bytes sent. ``bind`` first."""
        if self._north is None:
            raise RuntimeError("NmeaUdpSender.bind(frame) before send")
        utc = self._start_utc + datetime.timedelta(seconds=m.stamp_ns / 1e9)
        data = "".join(epoch_sentences(epoch_from_measurement(m, self._north, utc))).encode("ascii")
        sent = self._socket.sendto(data, self.address)
        self.epochs_sent += 1
        return sent

    def close(self) -> None:
        self._socket.close()
