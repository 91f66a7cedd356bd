"""What a log must be for Foxglove's panels (docs/foxglove.md), checked on a log read back: every channel's
schema a Foxglove schema (and decodes as one) or one of our documented JSON Schemas (and its message has only
the schema's fields), and every frame id a message is drawn in resolving to `map` through /tf and /tf_static
at that message's own time. Used by tests/logging/test_foxglove_logs.py and the two-process HIL test."""

from __future__ import annotations

import json
import pkgutil
from pathlib import Path

import foxglove_schemas_protobuf
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from google.protobuf.message import Message
from mcap.reader import make_reader

DOCS = Path(__file__).resolve().parents[2] / "docs" / "foxglove.md"
FOXGLOVE = {}
for module in pkgutil.iter_modules(foxglove_schemas_protobuf.__path__):
    if module.name.endswith("_pb2"):
        mod = __import__(f"foxglove_schemas_protobuf.{module.name}", fromlist=["x"])
        cls = getattr(mod, module.name[:-4], None)
        if isinstance(cls, type) and issubclass(cls, Message):
            FOXGLOVE[cls.DESCRIPTOR.full_name] = cls
JSON_TYPES = {"number": (int, float, type(None)), "integer": (int,), "string": (str,), "boolean": (bool,),
              "array": (list,), "object": (dict,), "null": (type(None),)}


def read_log(path):
    """{topic: (encoding, schema name, schema data, [messages])} of one MCAP file."""
    out = {}
    with open(path, "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages(log_time_order=True):
            entry = out.setdefault(channel.topic, (channel.message_encoding, schema.name, schema.data, []))
            entry[3].append(message)
    return out


def decoded(encoding, schema_name, message):
    if encoding == "protobuf":
        return FOXGLOVE[schema_name].FromString(message.data)
    return json.loads(message.data)


def _stamp_ns(msg, log_time_ns: int) -> int:
    stamp = getattr(msg, "timestamp", None)
    return stamp.seconds * 1_000_000_000 + stamp.nanos if stamp is not None and stamp.ByteSize() else log_time_ns


def _frames_used(msg, log_time_ns: int) -> list[tuple[str, int]]:
    """(frame id, time) of every frame a Foxglove message is drawn in (a transform is drawn in none: it
    makes the tree the others resolve through)."""
    if isinstance(msg, (FrameTransform, FrameTransforms)):
        return []
    if hasattr(msg, "entities"):
        return [(e.frame_id, _stamp_ns(e, log_time_ns)) for e in msg.entities]
    if isinstance(msg, Message) and "frame_id" in msg.DESCRIPTOR.fields_by_name:
        return [(msg.frame_id, _stamp_ns(msg, log_time_ns))]
    return []


class TransformTree:
    def __init__(self, log):
        self.edges: dict[str, list[tuple[int, str]]] = {}  # child -> [(time, parent)]
        for topic in ("/tf", "/tf_static"):
            encoding, name, _, messages = log.get(topic, ("", "", b"", []))
            for m in messages:
                msg = decoded(encoding, name, m)
                for t in msg.transforms if isinstance(msg, FrameTransforms) else [msg]:
                    self.edges.setdefault(t.child_frame_id, []).append((_stamp_ns(t, m.log_time), t.parent_frame_id))

    def resolves(self, frame: str, t_ns: int) -> bool:
        seen = set()
        while frame != "map":
            if frame in seen:
                return False
            seen.add(frame)
            known = [parent for stamp, parent in self.edges.get(frame, []) if stamp <= t_ns]
            if not known:
                return False
            frame = known[-1]
        return True


def check_log(log) -> dict[str, int]:
    """Checks every channel of ``log``; {frame id: messages drawn in it}."""
    documented = DOCS.read_text()
    tree, used = TransformTree(log), {}
    for topic, (encoding, name, schema, messages) in log.items():
        if encoding == "protobuf":
            assert name in FOXGLOVE, f"{topic}: {name} is not a Foxglove schema"
            assert FOXGLOVE[name].FromString(messages[0].data).ByteSize() > 0  # decodes, not empty
        else:
            assert encoding == "json", topic
            parsed = json.loads(schema)
            assert parsed["title"] == name and f"`{name}`" in documented, f"{topic}: {name} undocumented"
            record = json.loads(messages[0].data)
            props = parsed.get("properties")
            if props:  # an open object (offroad.MapConfig, the decoded CAN signals) has none to check against
                assert set(record) <= set(props), f"{topic}: fields {set(record) - set(props)} not in {name}"
                for key, value in record.items():
                    kinds = props[key].get("type")
                    kinds = kinds if isinstance(kinds, list) else [kinds] if kinds else []
                    assert not kinds or isinstance(value, tuple(t for k in kinds for t in JSON_TYPES[k])), (topic, key)
        for m in messages:
            msg = decoded(encoding, name, m)
            for frame, t_ns in _frames_used(msg, m.log_time):
                assert tree.resolves(frame, t_ns), f"{topic}: frame {frame!r} does not resolve to map at {t_ns} ns"
                used[frame] = used.get(frame, 0) + 1
    return used
