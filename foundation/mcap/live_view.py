"""The live view: the channels a log records, served as they are written over the Foxglove WebSocket
protocol (foxglove-sdk), so Foxglove (or any client of the protocol) watches a running vehicle or HIL.

The recorders call ``log`` with the bytes they have just serialised for the file, on their own writer
thread: the control loop pays nothing for a client, and a client sees exactly what the log keeps (the same
topics, schemas and encodings). Channels are advertised on their first message. The server runs in
foxglove-sdk's own (native) threads; a message nobody subscribes to is dropped there at once.

A client that connects late still gets what is written once: the messages of the latched topics (the static
transforms, the route, the map and CAN-protocol configuration, ``LATCHED``) are kept and sent again when a client
subscribes to them (with the next message the writer serves).

The server listens on a loopback address only (the protocol has no authentication; a viewer elsewhere
reaches it through an SSH tunnel, docs/foxglove.md). A failure to serve one message is counted, never
raised into the writer: the log on disk is what must not be lost.
"""

from __future__ import annotations

import ipaddress
import threading
from dataclasses import dataclass
from typing import Any

import pydantic
from pydantic import Field

from foundation.config import StrictModel

SUBPROTOCOL = "foxglove.sdk.v1"  # the WebSocket subprotocol foxglove-sdk's server speaks (its clients ask for it)
# topics written once (or rarely) that a viewer needs whenever it connects; "/config/…" too
LATCHED = frozenset({"/tf_static", "/route", "/route/scene", "/perception/map_config", "/perception/map_info",
                     "/ground_truth/terrain"})
LATCHED_KEEP = 16  # messages kept per latched topic (/tf_static holds one per mounted frame)


def is_latched(topic: str) -> bool:
    return topic in LATCHED or topic.startswith("/config/")


def is_event_topic(topic: str) -> bool:
    """A topic of events (/safety/events, …): each one matters, so none is thinned."""
    return topic.endswith("/events")


def check_loopback(host: str, what: str = "live view host") -> str:
    """``host`` if it is a loopback IP address (127.0.0.0/8 or ::1); a ValueError naming it otherwise."""
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        raise ValueError(f"{what} {host!r} is not an IP address (use 127.0.0.1)") from None
    if not address.is_loopback:
        raise ValueError(f"{what} {host!r} is not a loopback address: the live view serves without "
                         f"authentication, so it listens on 127.0.0.1 (or ::1) only; reach it from another "
                         f"machine through an SSH tunnel (docs/foxglove.md)")
    return host


class LiveConfig(StrictModel):
    """``[live]``: where ``--live`` serves the log's channels (Foxglove: "Open connection", Foxglove WebSocket,
    ws://HOST:PORT)."""

    host: str = Field("127.0.0.1", description="a loopback address: the protocol has no authentication (view "
                                               "from elsewhere through an SSH tunnel)")
    port: int = Field(8765, ge=0, le=65535, description="the WebSocket port (Foxglove's default 8765; 0: any free)")
    max_topic_rate_hz: float = Field(
        25.0, ge=0.0, le=1000.0,
        description="each topic served at most this often (a viewer needs no 100 Hz; the file keeps every message; "
                    "events and the latched topics are never thinned); 0: every message")

    @pydantic.field_validator("host")
    @classmethod
    def _loopback(cls, host: str) -> str:
        return check_loopback(host, "[live] host")


@dataclass(frozen=True)
class LiveViewStats:
    channels: int
    messages_served: int
    messages_thinned: int  # not served: within 1 / max_topic_rate_hz of the topic's last (the file has them)
    failures: int
    last_failure: str

    def line(self) -> str:
        """One line for a command's end: what the live view served, thinned and failed to serve."""
        failed = f"; last failure {self.last_failure}" if self.failures else ""
        return (f"live view served {self.messages_served} messages on {self.channels} channels "
                f"({self.messages_thinned} thinned to [live] max_topic_rate_hz), {self.failures} failures{failed}")


class LiveView:
    """A Foxglove WebSocket server on ``host``:``port`` (0: a free port, read back from ``port``), in its own
    foxglove-sdk context so two live views in one process never share channels."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765, name: str = "offroad-pilot",
                 max_topic_rate_hz: float = 0.0):
        check_loopback(host)
        if not 0 <= port <= 65535:
            raise ValueError(f"live view port {port} is outside 0..65535")
        if not 0.0 <= max_topic_rate_hz <= 1000.0:
            raise ValueError(f"live view max_topic_rate_hz {max_topic_rate_hz} is outside 0..1000")
        # a topic's next message is served no sooner than this after its last (by log time; latched ones always)
        self._min_gap_ns = int(1e9 / max_topic_rate_hz) if max_topic_rate_hz else 0
        self._last_served_ns: dict[str, int] = {}
        self._thinned = 0
        import foxglove  # here, not at import: only a command asked to serve live needs the server

        self._foxglove = foxglove
        self._context = foxglove.Context()
        self._latched: dict[str, list[tuple[bytes, int]]] = {}
        self._resend: set[str] = set()  # latched topics a client subscribed to since the last message
        self._lock = threading.Lock()
        view = self

        class _Subscriptions(foxglove.ServerListener):
            def on_subscribe(self, client, channel) -> None:  # a native thread: only note it, log nothing here
                if is_latched(channel.topic):
                    with view._lock:
                        view._resend.add(channel.topic)

        try:
            self._server = foxglove.start_server(context=self._context, host=host, port=port, name=name,
                                                 server_listener=_Subscriptions())
        except Exception as exc:  # noqa: BLE001 - the SDK's error type for a port in use, named for the user
            raise OSError(f"live view: cannot listen on {host}:{port}: {exc}") from None
        self.host = host
        self._channels: dict[str, Any] = {}
        self._served = 0
        self._failures = 0
        self._last_failure = ""
        self._closed = False

    @property
    def port(self) -> int:
        return int(self._server.port)

    @property
    def url(self) -> str:
        """What Foxglove opens: Open connection → Foxglove WebSocket → this."""
        return f"ws://{self.host}:{self.port}"

    def log(self, topic: str, message_encoding: str, schema_name: str, schema: Any, data: bytes,
            log_ns: int) -> None:
        """Serve one message as a log file holds it: ``schema`` is a protobuf class (encoding "protobuf") or
        JSON Schema bytes / a dict (encoding "json")."""
        if self._closed:
            return
        if self._min_gap_ns and not is_latched(topic) and not is_event_topic(topic):
            last = self._last_served_ns.get(topic)
            if last is not None and 0 <= log_ns - last < self._min_gap_ns:
                self._thinned += 1
                return
            self._last_served_ns[topic] = log_ns
        try:
            channel = self._channels.get(topic)
            if channel is None:
                channel = self._channel(topic, message_encoding, schema_name, schema)
            channel.log(data, log_time=log_ns)
            self._served += 1
            if is_latched(topic):
                kept = self._latched.setdefault(topic, [])
                kept.append((data, log_ns))
                del kept[:-LATCHED_KEEP]
            if self._resend:
                self._send_latched()
        except Exception as exc:  # noqa: BLE001 - a viewer's failure must never reach the log's writer
            self._failures += 1
            self._last_failure = f"{topic}: {type(exc).__name__}: {exc}"

    def _send_latched(self) -> None:
        with self._lock:
            topics, self._resend = self._resend, set()
        for topic in topics:
            for data, log_ns in self._latched.get(topic, ()):
                self._channels[topic].log(data, log_time=log_ns)
                self._served += 1

    def _channel(self, topic: str, message_encoding: str, schema_name: str, schema: Any) -> Any:
        with self._lock:
            channel = self._channels.get(topic)
            if channel is None:
                channel = self._foxglove.Channel(topic, schema=self._schema(message_encoding, schema_name, schema),
                                                 message_encoding=message_encoding, context=self._context)
                self._channels[topic] = channel
            return channel

    def _schema(self, message_encoding: str, schema_name: str, schema: Any) -> Any:
        if message_encoding == "protobuf":
            from mcap_protobuf.schema import build_file_descriptor_set

            return self._foxglove.Schema(name=schema.DESCRIPTOR.full_name, encoding="protobuf",
                                         data=build_file_descriptor_set(schema).SerializeToString())
        if message_encoding == "json":
            if isinstance(schema, dict):
                import json

                schema = json.dumps(schema).encode()
            return self._foxglove.Schema(name=schema_name, encoding="jsonschema", data=bytes(schema))
        raise ValueError(f"topic has message encoding {message_encoding!r}; the live view serves protobuf and json")

    def stats(self) -> LiveViewStats:
        return LiveViewStats(len(self._channels), self._served, self._thinned, self._failures, self._last_failure)

    def close(self) -> None:
        """Stop the server (clients are disconnected); idempotent."""
        if self._closed:
            return
        self._closed = True
        self._server.stop()

    def __enter__(self) -> "LiveView":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
