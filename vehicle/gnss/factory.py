"""The one call the runtime makes: an ``NmeaConfig`` and the world frame -> a running ``NmeaSource``."""

from __future__ import annotations

import time
from collections.abc import Callable

from vehicle.gnss.nmea_config import NmeaConfig
from vehicle.gnss.nmea_decoder import NmeaDecoder
from vehicle.gnss.nmea_source import NmeaSource


def open_nmea_source(config: NmeaConfig, frame, clock: Callable[[], int] = time.monotonic_ns) -> NmeaSource:
    """Open the configured port (``source`` "serial": ``device`` at ``baudrate``; "udp": bind
    ``bind_host:port``) and start its receive thread. Raises OSError (serial.SerialException is one) if
    the port cannot be opened or bound — at start-up, before anything moves. A UDP source's bound port
    (port 0: the one picked) is ``source.transport.port``."""
    read_timeout_s = min(0.01, config.epoch_gap_s / 2)
    if config.source == "serial":
        from vehicle.gnss.serial_transport import SerialTransport

        transport = SerialTransport(config.device, config.baudrate, read_timeout_s)
        name = "nmea-serial"
    else:
        from vehicle.gnss.udp_transport import UdpTransport

        transport = UdpTransport(config.bind_host, config.port, read_timeout_s)
        name = f"nmea-udp-{transport.port}"
    return NmeaSource(transport, NmeaDecoder(config, frame), clock, name)
