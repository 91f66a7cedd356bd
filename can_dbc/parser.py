"""``CanParser``: a received ``can.Message`` -> a ``DecodeResult``; never raises in the hot path.

Checks, in order: a standard (11-bit) data frame whose id is in the DBC (``UNKNOWN_ID``), the DBC
length (``BAD_LENGTH``), the CRC byte (``BAD_CRC``), then decoding with every payload value inside
its DBC range / value table (``DECODE_ERROR``). The counter is returned but not judged here: the
sequence check needs per-stream state and lives in ``vehicle.can_io.rx_validator``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from types import MappingProxyType

import can
from cantools.database.can import Database

from can_dbc.e2e import crc_ok, frame_counter
from can_dbc.signal_spec import MessageSpec, message_spec


class RejectReason(enum.Enum):
    """Why a frame was not decoded (``OK`` when it was)."""

    OK = "ok"
    UNKNOWN_ID = "unknown_id"  # id not in the DBC, an extended id, or an error frame
    BAD_LENGTH = "bad_length"  # DLC / data length differs from the DBC, or a remote frame
    BAD_CRC = "bad_crc"
    DECODE_ERROR = "decode_error"  # a value outside its DBC range or value table, or cantools failed


@dataclass(frozen=True, slots=True)
class DecodeResult:
    """One decoded frame. ``name`` is None only for ``UNKNOWN_ID``; ``signals`` (physical values of the
    payload signals, COUNTER and CRC excluded, enumerations as ints) is empty and ``counter`` None
    unless ``ok``."""

    ok: bool
    name: str | None
    signals: dict = field(default_factory=dict)
    counter: int | None = None
    reason: RejectReason = RejectReason.OK


_UNKNOWN = DecodeResult(False, None, reason=RejectReason.UNKNOWN_ID)


class CanParser:
    """Decodes frames of the messages in ``db``."""

    def __init__(self, db: Database) -> None:
        self._by_id: dict[int, MessageSpec] = {m.frame_id: message_spec(m) for m in db.messages if not m.is_extended_frame}
        self.names_by_id = MappingProxyType({i: s.name for i, s in self._by_id.items()})

    def message_name(self, msg: can.Message) -> str | None:
        """The DBC name of ``msg``'s id, None for an unknown or extended id or an error frame."""
        if msg.is_extended_id or msg.is_error_frame:
            return None
        spec = self._by_id.get(msg.arbitration_id)
        return None if spec is None else spec.name

    def decode(self, msg: can.Message) -> DecodeResult:
        """Check and decode ``msg``; a rejected frame is a result with ``ok=False``, never an exception."""
        if msg.is_extended_id or msg.is_error_frame:
            return _UNKNOWN
        spec = self._by_id.get(msg.arbitration_id)
        if spec is None:
            return _UNKNOWN
        data = bytes(msg.data)
        if msg.is_remote_frame or msg.dlc != spec.length or len(data) != spec.length:
            return DecodeResult(False, spec.name, reason=RejectReason.BAD_LENGTH)
        if not crc_ok(spec.frame_id, data):
            return DecodeResult(False, spec.name, reason=RejectReason.BAD_CRC)
        try:
            raw = spec.message.decode(data, decode_choices=False, scaling=False)
        except Exception:  # noqa: BLE001 - the hot path must not raise; the frame is counted as corrupt
            return DecodeResult(False, spec.name, reason=RejectReason.DECODE_ERROR)
        signals: dict[str, int | float] = {}
        for s in spec.payload:
            r = raw[s.name]
            if not s.raw_ok(r):
                return DecodeResult(False, spec.name, reason=RejectReason.DECODE_ERROR)
            signals[s.name] = s.signal.conversion.raw_to_scaled(r, decode_choices=False)
        return DecodeResult(True, spec.name, signals, frame_counter(data), RejectReason.OK)
