"""``CanParser``: a received ``can.Message`` -> a ``DecodeResult``; never raises in the hot path.

Checks, in order: a data frame whose id (11- or 29-bit, as the DBC says) is in the DBC
(``UNKNOWN_ID``), the DBC length (``BAD_LENGTH``), the message's checksum (``BAD_CRC``; none for a
message without one), then decoding with every payload value inside its DBC range / value table
(``DECODE_ERROR``), through the message's layout compiled once from cantools (can_dbc/compiled_codec.py).
The counter is returned but not judged here: the sequence check needs per-stream state and lives in
``vehicle.can_io.rx_validator``.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import can
from cantools.database.can import Database

from can_dbc.compiled_codec import CompiledMessage
from can_dbc.packer import message_specs
from can_dbc.protection import MessageProtection
from can_dbc.signal_spec import MessageSpec


class RejectReason(enum.Enum):
    """Why a frame was not decoded (``OK`` when it was)."""

    OK = "ok"
    UNKNOWN_ID = "unknown_id"  # id not in the DBC (with its 11/29-bit kind), or an error frame
    BAD_LENGTH = "bad_length"  # DLC / data length differs from the DBC, or a remote frame
    BAD_CRC = "bad_crc"  # the checksum does not match (any scheme)
    DECODE_ERROR = "decode_error"  # a value outside its DBC range or value table


@dataclass(frozen=True, slots=True)
class DecodeResult:
    """One decoded frame. ``name`` is None only for ``UNKNOWN_ID``; ``signals`` (physical values of the
    payload signals, counter and checksum excluded, enumerations as ints) is empty unless ``ok``;
    ``counter`` is None unless ``ok`` and the message has a counter."""

    ok: bool
    name: str | None
    signals: dict = field(default_factory=dict)
    counter: int | None = None
    reason: RejectReason = RejectReason.OK


_UNKNOWN = DecodeResult(False, None, reason=RejectReason.UNKNOWN_ID)


class CanParser:
    """Decodes frames of the messages in ``db``; ``protections`` as for ``CanPacker``."""

    def __init__(self, db: Database | None, protections: Mapping[str, MessageProtection] | None = None,
                 specs: Mapping[str, MessageSpec] | None = None) -> None:
        """``specs``: exactly these message specs instead of every message of ``db`` (a checked protocol's)."""
        specs = dict(specs) if specs is not None else message_specs(db, protections)
        self._by_id: dict[tuple[int, bool], MessageSpec] = {(s.frame_id, s.is_extended): s for s in specs.values()}
        self._by_name = specs
        # per message, its payload's compiled layout beside its range check (can_dbc/compiled_codec.py): the
        # decode is shifts and masks, cantools read once here
        # (None: signals that share bits, which no frame decodes: DECODE_ERROR, as cantools raised)
        self._compiled: dict[str, tuple[CompiledMessage, tuple] | None] = {}
        for s in specs.values():
            try:
                compiled = CompiledMessage(s.message)
            except ValueError:
                self._compiled[s.name] = None
                continue
            self._compiled[s.name] = (compiled, tuple((compiled.by_name[p.name], p) for p in s.payload))
        self.names_by_id = MappingProxyType({i: s.name for (i, ext), s in self._by_id.items() if not ext})

    def counter_modulo(self, name: str) -> int | None:
        """The range of ``name``'s alive counter (16 for a 4-bit one); None when it has none."""
        counter = self._by_name[name].layout.counter
        return None if counter is None else counter.modulo

    def message_name(self, msg: can.Message) -> str | None:
        """The DBC name of ``msg``'s id, None for an unknown id or an error frame."""
        if msg.is_error_frame:
            return None
        spec = self._by_id.get((msg.arbitration_id, bool(msg.is_extended_id)))
        return None if spec is None else spec.name

    def decode(self, msg: can.Message) -> DecodeResult:
        """Check and decode ``msg``; a rejected frame is a result with ``ok=False``, never an exception."""
        if msg.is_error_frame:
            return _UNKNOWN
        spec = self._by_id.get((msg.arbitration_id, bool(msg.is_extended_id)))
        if spec is None:
            return _UNKNOWN
        data = bytes(msg.data)
        if msg.is_remote_frame or msg.dlc != spec.length or len(data) != spec.length:
            return DecodeResult(False, spec.name, reason=RejectReason.BAD_LENGTH)
        layout = spec.layout
        if not layout.checksum_ok(spec.frame_id, data):
            return DecodeResult(False, spec.name, reason=RejectReason.BAD_CRC)
        plan = self._compiled[spec.name]
        if plan is None:
            return DecodeResult(False, spec.name, reason=RejectReason.DECODE_ERROR)
        compiled, payload = plan
        little, big = compiled.frame_ints(data)
        signals: dict[str, int | float] = {}
        for c, s in payload:
            r = ((big if c.big else little) >> c.shift) & c.mask
            if r & c.sign_bit:
                r -= c.sign_bit << 1
            if not s.raw_ok(r):
                return DecodeResult(False, spec.name, reason=RejectReason.DECODE_ERROR)
            signals[s.name] = r if c.scale is None else r * c.scale + c.offset
        counter = None if layout.counter is None else layout.counter.read(data)
        return DecodeResult(True, spec.name, signals, counter, RejectReason.OK)
