"""One NMEA line -> a typed record of what a GNSS fix needs, or the cause of its rejection.

Taken: GGA (position, fix quality, satellites, HDOP, altitude), RMC (position status, speed and course
over ground), VTG (speed and course over ground), HDT and THS (true heading), GST (position error
statistics: the covariance of the fix). Any talker (``$GP…``, ``$GN…``, ``$IN…``) unless the
configuration names the accepted ones.

The checksum is required and checked here, before pynmea2 sees the line, so the cause of a rejection is
exact: ``truncated`` (no ``$`` at the start, or no ``*hh`` at the end: the line was cut), ``checksum``
(``*hh`` does not match the XOR of the characters between ``$`` and ``*``), ``unsupported`` (a type or a
talker not taken here: GSA, GSV, proprietary ``$P…``), ``parse`` (not ASCII, or a field that is not what
its type says). pynmea2 (with its own strict check) splits the fields; every value used is converted
and range-checked here, because pynmea2 hands back the raw text of a field it cannot convert.
Nothing here raises: a receiver's garbage must not reach the real-time path as an exception.
"""

from __future__ import annotations

import datetime
import math
import re
from dataclasses import dataclass
from decimal import InvalidOperation

import pynmea2

import vehicle.gnss.ths_sentence  # noqa: F401  (registers THS with pynmea2)

REJECTION_CAUSES = ("checksum", "parse", "truncated", "unsupported")
KNOTS_TO_MPS = 1852.0 / 3600.0
KMPH_TO_MPS = 1.0 / 3.6
_FRAME = re.compile(rb"^\$(?P<body>[^*$]*)\*(?P<checksum>[0-9A-Fa-f]{2})\s*$")
_TAKEN = ("GGA", "RMC", "VTG", "HDT", "THS", "GST")


class Rejected(Exception):
    """A line not used, with ``cause`` one of REJECTION_CAUSES and a short ``reason``."""

    def __init__(self, cause: str, reason: str):
        super().__init__(reason)
        self.cause, self.reason = cause, reason


@dataclass(frozen=True)
class Gga:
    time: datetime.time | None
    latitude_deg: float  # NaN without a fix
    longitude_deg: float
    altitude_m: float  # above the WGS84 ellipsoid where the geoid separation is given, else above mean sea level
    fix_type: int
    satellites: int
    hdop: float  # 99 where not given


@dataclass(frozen=True)
class GroundVelocity:
    """RMC or VTG: speed over ground and its true course (NaN where the receiver left it empty)."""

    kind: str  # "RMC" | "VTG"
    time: datetime.time | None  # RMC's; VTG carries none
    speed_mps: float  # NaN: no valid velocity (RMC status V, VTG mode N)
    course_true_deg: float


@dataclass(frozen=True)
class TrueHeading:
    kind: str  # "HDT" | "THS"
    heading_true_deg: float  # NaN: not valid (empty, THS mode V or not accepted)


@dataclass(frozen=True)
class Gst:
    time: datetime.time | None
    std_latitude_m: float
    std_longitude_m: float
    std_altitude_m: float


Record = Gga | GroundVelocity | TrueHeading | Gst


def _float(value, name: str, low: float = -math.inf, high: float = math.inf, empty: float = math.nan) -> float:
    if value is None or value == "":
        return empty
    try:
        v = float(value)
    except (TypeError, ValueError, InvalidOperation):
        raise Rejected("parse", f"{name} {value!r} is not a number") from None
    if not (math.isfinite(v) and low <= v <= high):
        raise Rejected("parse", f"{name} {value!r} is outside [{low}, {high}]")
    return v


def _int(value, name: str, low: int, high: int, empty: int) -> int:
    if value is None or value == "":
        return empty
    if isinstance(value, str) and not value.isdigit():
        raise Rejected("parse", f"{name} {value!r} is not an integer")
    v = int(value)
    if not low <= v <= high:
        raise Rejected("parse", f"{name} {v} is outside [{low}, {high}]")
    return v


def _time(value) -> datetime.time | None:
    if value is None or value == "":
        return None
    if not isinstance(value, datetime.time):
        raise Rejected("parse", f"UTC time {value!r} is not hhmmss.ss")
    return value


def _angle(text: str, hemisphere: str, degree_digits: int, name: str, positive: str, negative: str) -> float:
    """ddmm.mmmm (latitude) / dddmm.mmmm (longitude) with its hemisphere letter -> signed degrees."""
    if text == "" and hemisphere == "":
        return math.nan
    if hemisphere not in (positive, negative) or len(text) < degree_digits + 2 or "." in text[:degree_digits + 2]:
        raise Rejected("parse", f"{name} {text!r} {hemisphere!r} is not {'d' * degree_digits}mm.mmmm with "
                                f"{positive} or {negative}")
    degrees = _float(text[:degree_digits], name, 0.0, 180.0)
    minutes = _float(text[degree_digits:], name, 0.0, 60.0)
    value = degrees + minutes / 60.0
    if value > (90.0 if degree_digits == 2 else 180.0):
        raise Rejected("parse", f"{name} {text!r} is out of range")
    return -value if hemisphere == negative else value


def checksum(body: bytes | str) -> int:
    """The NMEA checksum: XOR of the characters between ``$`` and ``*``."""
    data = body.encode("ascii") if isinstance(body, str) else body
    value = 0
    for b in data:
        value ^= b
    return value


class SentenceParser:
    def __init__(self, accepted_talkers: tuple[str, ...] = (), accept_estimated_heading: bool = False):
        self._talkers = frozenset(accepted_talkers)
        self._ths_modes = ("A", "E") if accept_estimated_heading else ("A",)

    def parse(self, line: bytes, cut: bool = False) -> Record:
        """The record of ``line``; raises ``Rejected`` (only that) when it is not used."""
        if cut:
            raise Rejected("truncated", f"cut sentence {line[:40]!r}")
        if line.startswith(b"!"):
            raise Rejected("unsupported", f"encapsulation sentence {line[:12]!r}")
        m = _FRAME.match(line)
        if m is None:
            if line.startswith(b"$") and b"*" in line and len(line.rstrip().rsplit(b"*", 1)[1]) == 2:
                raise Rejected("parse", f"checksum field of {line[:40]!r} is not two hex digits")
            raise Rejected("truncated", f"no $ … *hh framing: {line[:40]!r}")
        body = m.group("body")
        if checksum(body) != int(m.group("checksum"), 16):
            raise Rejected("checksum", f"checksum {m.group('checksum').decode()} of {body[:12]!r} should be "
                                       f"{checksum(body):02X}")
        try:
            text = line.decode("ascii")
        except UnicodeDecodeError:
            raise Rejected("parse", f"not ASCII: {line[:40]!r}") from None
        talker, kind = body[:2].decode("ascii", "replace"), body[2:5].decode("ascii", "replace")
        if body.startswith(b"P") or kind not in _TAKEN:
            raise Rejected("unsupported", f"sentence type {body[:5].decode('ascii', 'replace')}")
        if self._talkers and talker not in self._talkers:
            raise Rejected("unsupported", f"talker {talker} is not accepted")
        try:
            sentence = pynmea2.parse(text.strip(), check=True)
        except pynmea2.SentenceTypeError:
            raise Rejected("unsupported", f"sentence type {kind}") from None
        except Exception as exc:  # ChecksumError cannot happen here; ParseError and anything else pynmea2 raises
            raise Rejected("parse", f"{kind}: {exc}") from None
        try:
            return getattr(self, f"_{kind.lower()}")(sentence)
        except Rejected:
            raise
        except Exception as exc:  # a field pynmea2 could not make sense of
            raise Rejected("parse", f"{kind}: {exc!r}") from None

    # ------------------------------------------------------------------ one per type

    def _gga(self, s) -> Gga:
        fix_type = _int(s.gps_qual, "GGA quality", 0, 8, 0)
        lat = _angle(s.data[1], s.data[2], 2, "GGA latitude", "N", "S")
        lon = _angle(s.data[3], s.data[4], 3, "GGA longitude", "E", "W")
        if fix_type != 0 and not (math.isfinite(lat) and math.isfinite(lon)):
            raise Rejected("parse", f"GGA quality {fix_type} without a position")
        altitude = _float(s.altitude, "GGA altitude", -1000.0, 100_000.0)
        separation = _float(s.geo_sep, "GGA geoid separation", -200.0, 200.0, empty=0.0)
        return Gga(_time(s.timestamp), lat, lon, altitude + separation, fix_type,
                   _int(s.num_sats, "GGA satellites", 0, 99, 0), _float(s.horizontal_dil, "GGA HDOP", 0.0, 99.99, 99.0))

    def _rmc(self, s) -> GroundVelocity:
        valid = s.status == "A" and (s.mode_indicator or "A") not in ("N",)
        speed = _float(s.spd_over_grnd, "RMC speed", 0.0, 1000.0) * KNOTS_TO_MPS
        course = _float(s.true_course, "RMC course", 0.0, 360.0)
        return GroundVelocity("RMC", _time(s.timestamp), speed if valid else math.nan, course)

    def _vtg(self, s) -> GroundVelocity:
        valid = (s.faa_mode or "A") != "N"
        kmph = _float(s.spd_over_grnd_kmph, "VTG speed km/h", 0.0, 2000.0)
        speed = kmph * KMPH_TO_MPS if math.isfinite(kmph) else \
            _float(s.spd_over_grnd_kts, "VTG speed knots", 0.0, 1000.0) * KNOTS_TO_MPS
        course = _float(s.true_track, "VTG course", 0.0, 360.0)
        return GroundVelocity("VTG", None, speed if valid else math.nan, course)

    def _hdt(self, s) -> TrueHeading:
        heading = _float(s.heading, "HDT heading", 0.0, 360.0)
        if s.hdg_true not in ("T", ""):
            raise Rejected("parse", f"HDT reference {s.hdg_true!r} is not T")
        return TrueHeading("HDT", heading)

    def _ths(self, s) -> TrueHeading:
        heading = _float(s.heading, "THS heading", 0.0, 360.0)
        if s.mode not in ("A", "E", "M", "S", "V"):
            raise Rejected("parse", f"THS mode {s.mode!r} is not A, E, M, S or V")
        return TrueHeading("THS", heading if s.mode in self._ths_modes else math.nan)

    def _gst(self, s) -> Gst:
        return Gst(_time(s.timestamp), _float(s.std_dev_latitude, "GST latitude std", 0.0, 10_000.0),
                   _float(s.std_dev_longitude, "GST longitude std", 0.0, 10_000.0),
                   _float(s.std_dev_altitude, "GST altitude std", 0.0, 10_000.0))

