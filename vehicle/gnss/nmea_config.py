"""Configuration of an NMEA 0183 GNSS receiver (docs/design.md §4: strict, every field bounded).

The receiver talks over a serial port (``source = "serial"``: ``device``, ``baudrate``) or sends its
sentences as UDP datagrams (``source = "udp"``: listened for on ``bind_host:port``, loopback by default
so that nothing outside the vehicle computer reaches the estimator unless the file says so). The talker
(GP, GN, GL, GA, GB, BD, IN, …) is not part of the sentence type: any is accepted unless
``accepted_talkers`` names some.
"""

from __future__ import annotations

import ipaddress
import re
from typing import Literal

import pydantic
from pydantic import Field

from foundation.config import StrictModel

BAUD_RATES = (4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)


class NmeaConfig(StrictModel):
    source: Literal["serial", "udp"] = Field("serial", description="where the sentences come from")
    device: str = Field("/dev/ttyUSB0", min_length=1, max_length=200, description="serial device (source serial)")
    baudrate: int = Field(115200, description="serial line rate (source serial), one of "
                                              f"{', '.join(map(str, BAUD_RATES))}")
    bind_host: str = Field("127.0.0.1", description="IPv4 address to listen on (source udp)")
    port: int = Field(10110, ge=0, le=65535, description="UDP port (source udp; 10110 is NMEA-over-IP's; 0: a free "
                                                         "port, for tests)")
    accepted_talkers: tuple[str, ...] = Field(
        (), max_length=16, description="two-letter talker ids to accept (empty: any talker, the default)")
    heading_std_rad: float = Field(
        0.01, gt=0.0, le=1.0, description="1σ of an HDT / THS heading (the sentences carry none): a dual-antenna "
                                          "receiver with a 1 m baseline is good to about 0.2° = 0.0035 rad")
    accept_estimated_heading: bool = Field(
        False, description="use THS headings of mode E (dead-reckoned by the receiver), not only A (autonomous)")
    uere_gps_m: float = Field(3.0, gt=0.0, le=100.0, description="without GST: 1σ = HDOP × this at fix type 1")
    uere_dgps_m: float = Field(1.0, gt=0.0, le=100.0, description="… at fix type 2 (DGPS)")
    uere_rtk_float_m: float = Field(0.3, gt=0.0, le=100.0, description="… at fix type 5 (RTK float)")
    uere_rtk_fixed_m: float = Field(0.03, gt=0.0, le=100.0, description="… at fix type 4 (RTK fixed)")
    epoch_gap_s: float = Field(
        0.02, gt=0.0, le=0.5,
        description="a receiver sends an epoch's sentences as one burst: this long without a byte ends the epoch "
                    "(so does a sentence stamped with another UTC time); it is the latency a fix gains here")
    max_sentence_bytes: int = Field(
        256, ge=82, le=4096, description="a line longer than this without an end is dropped as cut (NMEA allows "
                                         "82 characters; receivers with extra precision send a little more)")
    max_pending: int = Field(16, ge=1, le=1000, description="fixes and headings kept for the next poll; older "
                                                            "ones are dropped, counted as superseded")

    @pydantic.field_validator("baudrate")
    @classmethod
    def _standard_rate(cls, v: int) -> int:
        if v not in BAUD_RATES:
            raise ValueError(f"baudrate {v} is not a standard rate")
        return v

    @pydantic.field_validator("bind_host")
    @classmethod
    def _ipv4(cls, v: str) -> str:
        try:
            ipaddress.IPv4Address(v)
        except ValueError:
            raise ValueError(f"bind_host {v!r} is not an IPv4 address") from None
        return v

    @pydantic.field_validator("accepted_talkers")
    @classmethod
    def _talkers(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        bad = [t for t in v if not re.fullmatch(r"[A-Z]{2}", t)]
        if bad:
            raise ValueError(f"accepted_talkers {bad} are not two upper-case letters")
        return v

    def uere_m(self, fix_type: int) -> float:
        """The HDOP multiplier of a fix type without GST (fix types that are not positions: the GPS one)."""
        return {2: self.uere_dgps_m, 4: self.uere_rtk_fixed_m, 5: self.uere_rtk_float_m}.get(fix_type, self.uere_gps_m)
