"""Records of one receiver epoch -> the project's ``GnssFix`` (and each true heading -> a ``HeadingSample``).

A receiver sends an epoch as a burst: GGA, RMC, VTG, GST in an order of its own (u-blox: RMC, VTG, GGA;
others GGA first). The records gather in one pending epoch, which ends when a record stamped with another
UTC time arrives, when a type already in it arrives again, or when the line has been quiet for
``epoch_gap_s`` (``flush_if_quiet``). Its fix is then:

- position, fix type, satellites, HDOP, altitude from the GGA (no GGA: no fix, counted);
- ``horizontal_std_m``: the GST's larger of the latitude / longitude 1σ (the estimator uses it on both
  axes, so the larger is the safe one); without a GST, HDOP × the fix type's UERE (NmeaConfig);
- the ground velocity from the VTG, else the RMC: speed and true course, rotated into the world frame by
  the meridian convergence (grid_north.py). A speed without a course (receivers leave the course empty at
  a standstill) is a zero velocity when the speed is zero, else none;
- ``stamp_ns``: when the epoch's first byte arrived (the receive clock; the sentences' UTC time is used
  only to tell epochs apart).

A heading (HDT / THS) becomes a ``HeadingSample`` at once, stamped with its arrival, its true bearing
turned into a world yaw at the latest fix's position (the frame origin before any).
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass, field

from foundation.rates import NS_PER_S
from vehicle.estimation.estimator_inputs import GnssFix, HeadingSample
from vehicle.gnss.grid_north import GridNorth
from vehicle.gnss.nmea_config import NmeaConfig
from vehicle.gnss.sentence_parser import Gga, GroundVelocity, Gst, Record, TrueHeading

MAX_STD_M = 999.0  # the estimator takes a horizontal_std_m below 1000 m


@dataclass
class _Epoch:
    first_ns: int
    time: datetime.time | None = None
    records: dict = field(default_factory=dict)  # "GGA" | "RMC" | "VTG" | "GST" -> record


class EpochAssembler:
    def __init__(self, config: NmeaConfig, grid_north: GridNorth):
        self._cfg = config
        self._north = grid_north
        self._gap_ns = int(config.epoch_gap_s * NS_PER_S)
        self._pending: _Epoch | None = None
        self._last_rx_ns: int | None = None
        self._position = (grid_north.frame.origin_lat_deg, grid_north.frame.origin_lon_deg)
        self.epochs_without_gga = 0
        self.headings_invalid = 0

    def heard(self, rx_ns: int) -> None:
        """Bytes arrived at ``rx_ns`` (a sentence may still be on its way: the epoch is not quiet)."""
        self._last_rx_ns = rx_ns

    def add(self, record: Record, rx_ns: int) -> list[GnssFix | HeadingSample]:
        """What ``record`` completes: a heading at once, a fix when it starts the next epoch."""
        out: list[GnssFix | HeadingSample] = []
        if isinstance(record, TrueHeading):
            if math.isfinite(record.heading_true_deg):
                yaw = self._north.yaw_from_bearing(record.heading_true_deg, *self._position)
                out.append(HeadingSample(rx_ns, yaw, self._cfg.heading_std_rad))
            else:
                self.headings_invalid += 1
            return out
        kind = "GST" if isinstance(record, Gst) else "GGA" if isinstance(record, Gga) else record.kind
        t = record.time
        p = self._pending
        if p is not None and (kind in p.records or (t is not None and p.time is not None and t != p.time)):
            out += self._flush()
        if self._pending is None:
            self._pending = _Epoch(rx_ns)
        if t is not None and self._pending.time is None:
            self._pending.time = t
        self._pending.records[kind] = record
        return out

    def flush_if_quiet(self, now_ns: int) -> list[GnssFix]:
        """The pending epoch's fix if nothing arrived for ``epoch_gap_s`` before ``now_ns``."""
        if self._pending is None or self._last_rx_ns is None or now_ns - self._last_rx_ns < self._gap_ns:
            return []
        return self._flush()

    def _flush(self) -> list[GnssFix]:
        p, self._pending = self._pending, None
        gga = p.records.get("GGA")
        if gga is None:
            self.epochs_without_gga += 1
            return []
        if gga.fix_type != 0:
            self._position = (gga.latitude_deg, gga.longitude_deg)
        ve, vn = self._velocity(p.records.get("VTG") or p.records.get("RMC"))
        std = self._std(gga, p.records.get("GST"))
        return [GnssFix(p.first_ns, gga.latitude_deg, gga.longitude_deg, gga.altitude_m, std, gga.fix_type,
                        gga.satellites, gga.hdop, ve, vn)]

    def _std(self, gga: Gga, gst: Gst | None) -> float:
        if gga.fix_type == 0:
            return math.nan
        if gst is not None:
            std = max(gst.std_latitude_m, gst.std_longitude_m)
            if math.isfinite(std) and std > 0.0:
                return min(std, MAX_STD_M)
        return min(max(gga.hdop, 0.1) * self._cfg.uere_m(gga.fix_type), MAX_STD_M)

    def _velocity(self, v: GroundVelocity | None) -> tuple[float, float]:
        nan = math.nan
        if v is None or not math.isfinite(v.speed_mps):
            return nan, nan
        if not math.isfinite(v.course_true_deg):
            return (0.0, 0.0) if v.speed_mps == 0.0 else (nan, nan)
        yaw = self._north.yaw_from_bearing(v.course_true_deg, *self._position)
        return v.speed_mps * math.cos(yaw), v.speed_mps * math.sin(yaw)
