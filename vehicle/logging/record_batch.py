"""``RecordBatch``: many records of the runtime log queued as one mailbox entry, built on the writer thread.

The 100 Hz controller writes ~14 records a cycle (the received and sent frames, the decoded messages, the
estimate, setpoints and gate). One by one, each pays the log's lock and queue check and has its fields or
JSON made on the loop thread. A batch has the log's ``write_*`` methods: each write still checks its input,
registers its topic and takes its sequence number at once — a bad input is refused and counted exactly as
the log would, and a batch the full queue drops leaves its gaps in the sequence numbers — but it only
appends; the CAN frame's fields, the decoded message's JSON and every record's payload are built on the
writer thread, and ``send()`` queues the lot under one lock (all or none). The common case (an integer
time, a topic already registered with its type) is checked inline, the rest by the log's own checks.

What a write hands over must not change after it: the frames (the cycle's own, new every cycle), the
builders' inputs (frozen snapshots); a decoded mapping is copied. A frame that cannot be read there (not a
``can.Message``) is counted on the writer thread as ``deferred_bad_payload``.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from typing import Any

import can
import orjson

from vehicle.logging.can_channels import (
    CAN_FRAME_SCHEMA,
    CAN_FRAME_SCHEMA_NAME,
    CAN_TOPICS,
    DECODED_SCHEMA,
    DECODED_SCHEMA_NAME,
    can_frame_fields,
    can_frame_json,
    decoded_json,
    decoded_topic,
)
from vehicle.logging.mailbox import Deferred

MAX_LOG_NS = 2 ** 64 - 1


def _frame_json(msg: can.Message, direction: str, log_ns: int) -> bytes:
    return can_frame_json(can_frame_fields(msg, direction, log_ns))


class RecordBatch:
    """Records for one ``RuntimeLog`` (``log.batch()``); ``send()`` queues them. Each ``write_*`` returns
    False where the log would refuse the record (counted there), True once it is in the batch."""

    __slots__ = ("_log", "_items")

    def __init__(self, log) -> None:
        self._log = log
        self._items: list = []

    def __len__(self) -> int:
        return len(self._items)

    def write_can_frame(self, msg: can.Message, direction: str, now_ns: int) -> bool:
        """A raw frame for ``/can/rx`` or ``/can/tx`` (``direction`` "rx"/"tx")."""
        topic = CAN_TOPICS.get(direction)
        if topic is None or type(now_ns) is not int or not 0 <= now_ns <= MAX_LOG_NS:
            try:
                if topic is None:
                    raise ValueError(f"CAN frame direction must be 'rx' or 'tx', got {direction!r}")
                now_ns = self._log._check_time(now_ns)
            except (ValueError, TypeError) as exc:
                return self._log._reject("bad_can_frame", f"CAN frame ({direction!r}): {exc}")
        return self._add(topic, CAN_FRAME_SCHEMA_NAME, CAN_FRAME_SCHEMA,
                         Deferred(_frame_json, bytes, (msg, direction, now_ns)), now_ns)

    def write_decoded(self, name: str, signals: Mapping[str, Any], counter: int | None, now_ns: int) -> bool:
        """A DBC-decoded message on ``/can/decoded/<name>``."""
        log = self._log
        topic = log._decoded_topics.get(name)
        try:
            if topic is None:
                topic = log._decoded_topics.setdefault(name, decoded_topic(name))
            if type(now_ns) is not int or not 0 <= now_ns <= MAX_LOG_NS:
                now_ns = log._check_time(now_ns)
            if counter is not None and type(counter) is not int:
                counter = operator.index(counter)
            snapshot = dict(signals)
        except (ValueError, TypeError) as exc:
            return log._reject("bad_payload", f"decoded {name!r}: {exc}")
        return self._add(topic, DECODED_SCHEMA_NAME, DECODED_SCHEMA,
                         Deferred(decoded_json, bytes, (snapshot, counter, now_ns)), now_ns)

    def write_json(self, topic: str, schema_name: str, schema: Mapping[str, Any], payload: Mapping[str, Any],
                   log_ns: int) -> bool:
        """``payload`` serialised now (rare records: the gate's events), like ``RuntimeLog.write_json``."""
        log = self._log
        try:
            log_ns = log._check_time(log_ns)
            data = orjson.dumps(payload, option=orjson.OPT_SERIALIZE_NUMPY)
        except (ValueError, TypeError) as exc:
            return log._reject("bad_payload", f"topic {topic!r}: {exc}")
        return self._add(topic, schema_name, schema, data, log_ns)

    def write_json_deferred(self, topic: str, schema_name: str, schema: Mapping[str, Any],
                            make_payload: Callable[[], Mapping[str, Any]], log_ns: int) -> bool:
        """A JSON record built and serialised on the writer thread (``RuntimeLog.write_json_deferred``)."""
        if type(log_ns) is not int or not 0 <= log_ns <= MAX_LOG_NS or not callable(make_payload):
            try:
                log_ns = self._log._check_time(log_ns)
            except (ValueError, TypeError) as exc:
                return self._log._reject("bad_payload", f"topic {topic!r}: {exc}")
            if not callable(make_payload):
                return self._log._reject("bad_payload", f"topic {topic!r}: the record builder is not callable")
        return self._add(topic, schema_name, schema, Deferred(make_payload, None), log_ns)

    def write_proto_deferred(self, topic: str, message_type: type, make_message: Callable[[], Any],
                             log_ns: int) -> bool:
        """A protobuf message built and serialised on the writer thread (``RuntimeLog.write_proto_deferred``)."""
        log = self._log
        try:
            log_ns = log._check_time(log_ns)
            type_name = message_type.DESCRIPTOR.full_name
        except Exception as exc:  # noqa: BLE001
            return log._reject("bad_payload", f"topic {topic!r}: not a protobuf message type ({exc})")
        if not callable(make_message):
            return log._reject("bad_payload", f"topic {topic!r}: the record builder is not callable")
        info = log._topic(topic, "protobuf", type_name, message_type)
        if info is None:
            return False
        self._items.append((topic, info, Deferred(make_message, message_type), log_ns, next(info.sequence)))
        return True

    def send(self) -> bool:
        """Queue every record written so far as one entry (all or none: a full queue drops them all, counted
        in ``dropped_queue_full``) and empty the batch. False: dropped, or the log is closed."""
        items, self._items = self._items, []
        return self._log._enqueue_batch(items)

    def _add(self, topic: str, schema_name: str, schema: Any, payload: Any, log_ns: int) -> bool:
        """A JSON channel's record; its topic registered (or checked) by the log where it is not yet."""
        info = self._log._topics.get(topic)
        if info is None or info.encoding != "json" or info.schema_name != schema_name:
            info = self._log._topic(topic, "json", schema_name, schema)
            if info is None:
                return False
        self._items.append((topic, info, payload, log_ns, next(info.sequence)))
        return True
