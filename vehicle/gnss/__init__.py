"""GNSS receivers speaking NMEA 0183 (GGA, RMC, VTG, HDT / THS, GST) over a serial port or UDP: the bytes
become the estimator's ``GnssFix`` and ``HeadingSample`` (vehicle/estimation/), bad sentences are counted
by cause and never raised into the real-time path.

``open_nmea_source(NmeaConfig, frame)`` -> ``NmeaSource``; each cycle ``with_nmea(inputs,
source.poll(now_ns))``. ``NmeaDecoder`` is the same chain without I/O, for tests and replays.
"""

from vehicle.gnss.estimator_feed import with_nmea
from vehicle.gnss.factory import open_nmea_source
from vehicle.gnss.nmea_config import NmeaConfig
from vehicle.gnss.nmea_decoder import NmeaBatch, NmeaDecoder
from vehicle.gnss.nmea_source import NmeaSource
from vehicle.gnss.nmea_stats import NmeaStats

__all__ = ["NmeaBatch", "NmeaConfig", "NmeaDecoder", "NmeaSource", "NmeaStats", "open_nmea_source", "with_nmea"]
