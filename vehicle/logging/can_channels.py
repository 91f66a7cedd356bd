"""The raw and decoded CAN channels of the runtime log: topics, JSON Schemas, and both directions
of the payload conversion (a ``can.Message`` into the log and back out for export)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import can
import orjson

CAN_RX_TOPIC = "/can/rx"
CAN_TX_TOPIC = "/can/tx"
CAN_TOPICS = {"rx": CAN_RX_TOPIC, "tx": CAN_TX_TOPIC}
DECODED_TOPIC_PREFIX = "/can/decoded/"

CAN_FRAME_SCHEMA_NAME = "offroad.CanFrame"
CAN_FRAME_SCHEMA: dict[str, Any] = {
    "title": CAN_FRAME_SCHEMA_NAME,
    "description": "One classic CAN frame as seen on the bus by the controller (received or sent).",
    "type": "object",
    "properties": {
        "stamp_ns": {"type": "integer", "description": "controller clock (time.monotonic_ns) when read or sent"},
        "arbitration_id": {"type": "integer", "minimum": 0, "maximum": 0x1FFFFFFF},
        "is_extended_id": {"type": "boolean", "description": "29-bit id if true, else 11-bit"},
        "dlc": {"type": "integer", "minimum": 0, "maximum": 15},
        "data": {"type": "string", "description": "payload bytes as lower-case hex, two digits per byte"},
        "direction": {"enum": ["rx", "tx"]},
        "channel": {"type": ["string", "null"], "description": "bus channel, e.g. can0; null if the bus gave none"},
    },
    "required": ["stamp_ns", "arbitration_id", "is_extended_id", "dlc", "data", "direction", "channel"],
}

DECODED_SCHEMA_NAME = "offroad.CanDecoded"
DECODED_SCHEMA: dict[str, Any] = {
    "title": DECODED_SCHEMA_NAME,
    "description": "One CAN message decoded with the DBC (can_dbc/); choice signals are stored by name.",
    "type": "object",
    "properties": {
        "stamp_ns": {"type": "integer"},
        "counter": {"type": ["integer", "null"], "description": "alive counter; null for messages without one"},
        "signals": {"type": "object", "additionalProperties": {"type": ["number", "string", "boolean"]}},
    },
    "required": ["stamp_ns", "counter", "signals"],
}

# What the hot path snapshots from a can.Message (immutable, so the caller may reuse its message).
CanFrameFields = tuple[int, int, bool, int, bytes, str, str | None]


def can_frame_fields(msg: can.Message, direction: str, now_ns: int) -> CanFrameFields:
    """Snapshot of ``msg`` for the writer thread. ``direction`` must be "rx" or "tx" (ValueError otherwise)."""
    if direction not in CAN_TOPICS:
        raise ValueError(f"CAN frame direction must be 'rx' or 'tx', got {direction!r}")
    channel = None if msg.channel is None else str(msg.channel)
    return (now_ns, int(msg.arbitration_id), bool(msg.is_extended_id), int(msg.dlc), bytes(msg.data), direction,
            channel)


def can_frame_json(fields: CanFrameFields) -> bytes:
    stamp_ns, arbitration_id, is_extended_id, dlc, data, direction, channel = fields
    return json.dumps({"stamp_ns": stamp_ns, "arbitration_id": arbitration_id, "is_extended_id": is_extended_id,
                       "dlc": dlc, "data": data.hex(), "direction": direction, "channel": channel}).encode()


def can_message_from_json(payload: Mapping[str, Any], timestamp_s: float) -> can.Message:
    """The inverse of ``can_frame_json`` (for export); ``timestamp_s`` is the time the writer should print.

    Raises ValueError naming the missing or malformed field."""
    try:
        data = bytes.fromhex(payload["data"])
        return can.Message(timestamp=timestamp_s, arbitration_id=int(payload["arbitration_id"]),
                           is_extended_id=bool(payload["is_extended_id"]), dlc=int(payload["dlc"]), data=data,
                           is_rx=payload["direction"] == "rx", channel=payload.get("channel"), check=True)
    except KeyError as exc:
        raise ValueError(f"CAN frame record lacks field {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"malformed CAN frame record: {exc}") from None


def decoded_topic(message_name: str) -> str:
    """``/can/decoded/<MESSAGE_NAME>``; a name that is not one DBC identifier is a ValueError."""
    if not message_name or not message_name.replace("_", "a").isalnum():
        raise ValueError(f"decoded CAN message name must be a DBC identifier, got {message_name!r}")
    return DECODED_TOPIC_PREFIX + message_name


def decoded_json(signals: Mapping[str, Any], counter: int | None, now_ns: int) -> bytes:
    """JSON of a decoded message (orjson: ~10× json's speed on the 100 Hz path; a non-finite value is
    null, JSON has no NaN). cantools' NamedSignalValue (a choice) is stored by its name."""
    try:
        return orjson.dumps({"stamp_ns": now_ns, "counter": counter, "signals": dict(signals)},
                            default=_choice_name, option=orjson.OPT_SERIALIZE_NUMPY)
    except orjson.JSONEncodeError as exc:
        raise ValueError(str(exc)) from None


def _choice_name(value: Any) -> Any:
    name = getattr(value, "name", None)
    if isinstance(name, str) and hasattr(value, "value"):
        return name
    raise TypeError(f"signal value {value!r} of type {type(value).__name__} is not JSON serialisable")
