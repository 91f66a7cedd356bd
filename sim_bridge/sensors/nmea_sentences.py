"""NMEA 0183 sentences from the simulated GNSS: what a real receiver would send for a simulated epoch.

The simulator's GNSS (gnss.py) measures in the world frame; a receiver speaks WGS84 and true bearings.
``epoch_from_measurement`` turns a ``GnssMeasurement`` (and, for a dual-antenna receiver, the vehicle's
yaw) into an ``NmeaEpoch`` — the ground velocity's world direction and the yaw turned into true bearings by
the meridian convergence (vehicle/gnss/grid_north.py, the inverse of what the onboard decoder applies) —
and ``epoch_sentences`` writes its GGA, RMC, VTG, HDT (or THS), GST with correct checksums, CR LF ended.
Positions are written to 1e-7 minutes (0.2 mm), so the stream carries the simulator's RTK noise
unrounded. Used by the tests of the onboard NMEA decoder (tests/gnss/) and for feeding a receiver's
stream to a controller under test.
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass

from sim_bridge.sensors.gnss import GnssMeasurement
from vehicle.gnss.grid_north import GridNorth
from vehicle.gnss.sentence_parser import KNOTS_TO_MPS, checksum

_RMC_MODE = {0: "N", 1: "A", 2: "D", 4: "R", 5: "F"}


@dataclass(frozen=True)
class NmeaEpoch:
    """One receiver epoch in the receiver's terms; NaN fields are left empty in the sentences."""

    utc: datetime.datetime
    latitude_deg: float
    longitude_deg: float
    altitude_m: float  # ellipsoidal (written with a geoid separation of 0)
    fix_type: int
    satellites: int
    hdop: float
    std_latitude_m: float
    std_longitude_m: float
    std_altitude_m: float
    speed_mps: float
    course_true_deg: float
    heading_true_deg: float = math.nan  # a dual-antenna receiver's true heading (NaN: none)


def sentence(body: str) -> str:
    """``$body*hh`` with its CR LF."""
    return f"${body}*{checksum(body):02X}\r\n"


def _number(value: float, digits: int) -> str:
    return "" if not math.isfinite(value) else f"{value:.{digits}f}"


def _latitude(deg: float) -> tuple[str, str]:
    if not math.isfinite(deg):
        return "", ""
    a = abs(deg)
    d = int(a)
    return f"{d:02d}{(a - d) * 60.0:010.7f}", "N" if deg >= 0 else "S"


def _longitude(deg: float) -> tuple[str, str]:
    if not math.isfinite(deg):
        return "", ""
    a = abs(deg)
    d = int(a)
    return f"{d:03d}{(a - d) * 60.0:010.7f}", "E" if deg >= 0 else "W"


def _hhmmss(utc: datetime.datetime) -> str:
    return utc.strftime("%H%M%S") + f".{utc.microsecond // 10_000:02d}"


def epoch_from_measurement(m: GnssMeasurement, grid_north: GridNorth, utc: datetime.datetime,
                           heading_yaw_rad: float | None = None) -> NmeaEpoch:
    """The receiver's view of a simulated measurement; ``heading_yaw_rad`` (world yaw) adds a true heading."""
    fix = int(m.fix)
    ve, vn = float(m.velocity_enu_mps[0]), float(m.velocity_enu_mps[1])
    lat, lon = float(m.latitude_deg), float(m.longitude_deg)
    at = (lat, lon) if fix != 0 else (grid_north.frame.origin_lat_deg, grid_north.frame.origin_lon_deg)
    speed = math.hypot(ve, vn) if fix != 0 else math.nan
    course = grid_north.bearing_from_yaw(math.atan2(vn, ve), *at) if fix != 0 and speed > 0.0 else math.nan
    heading = grid_north.bearing_from_yaw(heading_yaw_rad, *at) if heading_yaw_rad is not None else math.nan
    return NmeaEpoch(utc, lat, lon, float(m.altitude_m), fix, int(m.satellites), float(m.hdop),
                     float(m.horizontal_std_m), float(m.horizontal_std_m), float(m.vertical_std_m), speed, course,
                     heading)


def epoch_sentences(e: NmeaEpoch, talker: str = "GN",
                    types: tuple[str, ...] = ("GGA", "RMC", "VTG", "HDT", "GST")) -> list[str]:
    """The epoch's sentences in the order of ``types`` (HDT / THS only where the epoch has a heading)."""
    t = _hhmmss(e.utc)
    lat, ns = _latitude(e.latitude_deg)
    lon, ew = _longitude(e.longitude_deg)
    fix = e.fix_type != 0
    knots = e.speed_mps / KNOTS_TO_MPS
    out = []
    for kind in types:
        if kind == "GGA":
            body = (f"{talker}GGA,{t},{lat},{ns},{lon},{ew},{e.fix_type},{e.satellites:02d},{e.hdop:.1f},"
                    f"{_number(e.altitude_m, 3) if fix else ''},M,{'0.0' if fix else ''},M,,")
        elif kind == "RMC":
            body = (f"{talker}RMC,{t},{'A' if fix else 'V'},{lat},{ns},{lon},{ew},{_number(knots, 3)},"
                    f"{_number(e.course_true_deg, 2)},{e.utc.strftime('%d%m%y')},,,{_RMC_MODE.get(e.fix_type, 'A')}")
        elif kind == "VTG":
            body = (f"{talker}VTG,{_number(e.course_true_deg, 2)},T,,M,{_number(knots, 3)},N,"
                    f"{_number(e.speed_mps * 3.6, 3)},K,{_RMC_MODE.get(e.fix_type, 'A')}")
        elif kind in ("HDT", "THS"):
            if not math.isfinite(e.heading_true_deg):
                continue
            body = f"{talker}{kind},{e.heading_true_deg:.3f},{'T' if kind == 'HDT' else 'A'}"
        elif kind == "GST":
            if not fix:
                continue
            rms = math.hypot(e.std_latitude_m, e.std_longitude_m)
            body = (f"{talker}GST,{t},{rms:.3f},{max(e.std_latitude_m, e.std_longitude_m):.3f},"
                    f"{min(e.std_latitude_m, e.std_longitude_m):.3f},0.0,{e.std_latitude_m:.3f},"
                    f"{e.std_longitude_m:.3f},{e.std_altitude_m:.3f}")
        else:
            raise ValueError(f"no writer for NMEA sentence type {kind!r}")
        out.append(sentence(body))
    return out
