"""``RxReason`` and ``RxResult``: the verdict on one received frame."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field


class RxReason(enum.Enum):
    """Why a frame was rejected (``OK`` when accepted). The first five mirror ``can_dbc.parser.RejectReason``."""

    OK = "ok"
    UNKNOWN_ID = "unknown_id"
    BAD_LENGTH = "bad_length"
    BAD_CRC = "bad_crc"
    DECODE_ERROR = "decode_error"
    NOT_EXPECTED = "not_expected"  # a DBC message this receiver does not listen to (e.g. our own commands)
    REPEATED_COUNTER = "repeated_counter"  # same counter as the previous frame: a stuck sender
    SKIPPED_COUNTER = "skipped_counter"  # counter not previous + 1: frames lost or out of order


@dataclass(frozen=True, slots=True)
class RxResult:
    """One frame's verdict. ``name`` is None only for ``UNKNOWN_ID``; ``signals`` is empty and
    ``counter`` None unless the frame passed the CRC (``counter`` is set for counter rejections too)."""

    ok: bool
    name: str | None
    signals: dict = field(default_factory=dict)
    reason: RxReason = RxReason.OK
    counter: int | None = None
