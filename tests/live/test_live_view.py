"""The live view (foundation/mcap/live_view.py) served by a real foxglove-sdk server on 127.0.0.1 and watched
by a real WebSocket client (lab/viewer/live_client.py, the protocol Foxglove speaks)."""

from __future__ import annotations

import json
import time

import pytest
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform

from foundation.mcap.foxglove_messages import frame_transform
from foundation.mcap.live_view import LiveView, check_loopback
from lab.viewer.live_client import BackgroundWatcher

SCHEMA = json.dumps({"type": "object", "properties": {"i": {"type": "integer"}}}).encode()


def _serve(view: LiveView, count: int, first: int = 0) -> None:
    for i in range(first, first + count):
        view.log("/counter", "json", "Counter", SCHEMA, json.dumps({"i": i}).encode(), 1_000 + i)
        tf = frame_transform("map", "base_link", (float(i), 0.0, 0.0), (0, 0, 0, 1), 1_000 + i)
        view.log("/tf", "protobuf", "", FrameTransform, tf.SerializeToString(), 1_000 + i)
        time.sleep(0.01)


def _until(condition, what: str, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"no {what} within {timeout_s:g} s"
        time.sleep(0.02)


def _subscribed(view: LiveView, watcher: BackgroundWatcher) -> None:
    """Probe messages (i < 0, log times below 1000 ns) until the client receives both topics': from then on
    the subscription is in force on the server."""
    probe = -1_000

    def received_both() -> bool:
        nonlocal probe
        got = watcher.received.messages
        if got.get("/counter") and got.get("/tf"):
            return True
        _serve(view, 1, first=probe)
        probe += 1
        return False

    watcher.wait_subscribed({"/counter", "/tf"})
    _until(received_both, "probe message")


def _served(watcher: BackgroundWatcher, topic: str) -> list[int]:
    return [json.loads(d)["i"] for _, d in watcher.received.messages.get(topic, []) if json.loads(d)["i"] >= 0]


def test_a_client_receives_every_channel_with_its_schema_and_messages():
    with LiveView("127.0.0.1", 0) as view:
        _serve(view, 1)  # the channels exist (advertised) before the client connects
        watcher = BackgroundWatcher(f"ws://127.0.0.1:{view.port}", seconds=60)
        _subscribed(view, watcher)
        probes = view.stats().messages_served
        _serve(view, 50)
        _until(lambda: 49 in _served(watcher, "/counter") and len(watcher.received.messages["/tf"]) >= 50,
               "last message")
        got = watcher.stop()
        stats = view.stats()
    counters = [json.loads(data)["i"] for _, data in got.messages["/counter"]]
    assert all(i < 0 for i in counters[:-50])  # before the 50: the probes alone
    assert got.server_name == "offroad-pilot"
    assert got.topics() == {"/counter", "/tf"}
    by_topic = {c["topic"]: c for c in got.channels.values()}
    assert by_topic["/counter"]["encoding"] == "json" and by_topic["/counter"]["schemaName"] == "Counter"
    assert json.loads(by_topic["/counter"]["schema"]) == json.loads(SCHEMA)
    assert by_topic["/tf"]["encoding"] == "protobuf"
    assert by_topic["/tf"]["schemaName"] == "foxglove.FrameTransform"
    # the 50 messages served once the subscription held, in order, each once: 0, 1, …, 49
    assert counters[-50:] == list(range(50))
    # the log time travels with each message: 1000 + i ns
    assert [t for t, _ in got.messages["/counter"][-50:]] == [1_000 + i for i in range(50)]
    tfs = [FrameTransform.FromString(data) for _, data in got.messages["/tf"][-50:]]
    assert [t.translation.x for t in tfs] == [float(i) for i in range(50)]
    assert tfs[0].parent_frame_id == "map" and tfs[0].child_frame_id == "base_link"
    assert stats.channels == 2 and stats.failures == 0
    assert stats.messages_served == probes + 2 * 50  # the probes, then the two channels' 50 each


def test_a_message_the_view_cannot_serve_is_counted_not_raised():
    with LiveView("127.0.0.1", 0) as view:
        view.log("/odd", "cbor", "Odd", b"", b"\x00", 1)  # an encoding the view does not serve
        view.log("/odd", "cbor", "Odd", b"", b"\x00", 2)
        stats = view.stats()
    assert stats.failures == 2 and stats.messages_served == 0  # each counted once, nothing raised
    assert "cbor" in stats.last_failure


@pytest.mark.parametrize("host", ["0.0.0.0", "192.168.1.10", "vehicle.local", ""])
def test_the_view_listens_on_loopback_only(host):
    with pytest.raises(ValueError, match="live view host"):
        check_loopback(host)
    with pytest.raises(ValueError, match="live view host"):
        LiveView(host, 0)


def test_loopback_addresses_are_accepted():
    assert check_loopback("127.0.0.1") == "127.0.0.1"
    assert check_loopback("127.0.0.5") == "127.0.0.5"  # all of 127.0.0.0/8 is loopback
    assert check_loopback("::1") == "::1"


def test_a_port_outside_the_range_is_refused():
    with pytest.raises(ValueError, match="port 70000"):
        LiveView("127.0.0.1", 70000)


def test_a_late_client_gets_the_latched_topics_again():
    """/tf_static is written once, at start; a client that subscribes later still gets both transforms."""
    with LiveView("127.0.0.1", 0) as view:
        for child in ("lidar", "gnss"):
            tf = frame_transform("base_link", child, (1.0, 0.0, 2.0), (0, 0, 0, 1), 5)
            view.log("/tf_static", "protobuf", "", FrameTransform, tf.SerializeToString(), 5)
        _serve(view, 1)  # /counter and /tf advertised before the client comes
        watcher = BackgroundWatcher(f"ws://127.0.0.1:{view.port}", seconds=60)
        watcher.wait_subscribed({"/tf_static"})
        _subscribed(view, watcher)  # the messages served meanwhile carry the re-send
        _until(lambda: len(watcher.received.messages.get("/tf_static", [])) >= 2, "re-sent /tf_static")
        time.sleep(0.3)  # a duplicate would come with the next messages served
        _serve(view, 5)
        _until(lambda: 4 in _served(watcher, "/counter"), "last message")
        got = watcher.stop()
    children = sorted(FrameTransform.FromString(d).child_frame_id for _, d in got.messages["/tf_static"])
    assert children == ["gnss", "lidar"]  # both kept messages, sent once to the new subscriber
    assert _served(watcher, "/counter") == [0, 1, 2, 3, 4]  # an unlatched topic: what came after the subscription


def test_a_topic_is_served_at_most_at_its_rate_and_latched_ones_always():
    with LiveView("127.0.0.1", 0, max_topic_rate_hz=25.0) as view:
        for i in range(100):  # 1 s of a 100 Hz topic: log times 0, 10, …, 990 ms
            view.log("/counter", "json", "Counter", SCHEMA, json.dumps({"i": i}).encode(), i * 10_000_000)
        for i in range(3):  # a latched topic at the same rate is never thinned
            tf = frame_transform("base_link", "lidar", (0.0, 0.0, 0.0), (0, 0, 0, 1), i)
            view.log("/tf_static", "protobuf", "", FrameTransform, tf.SerializeToString(), i)
        stats = view.stats()
    # 25 Hz = one per 40 ms: the messages at 0, 40, …, 960 ms are served (25), the other 75 thinned
    assert stats.messages_served == 25 + 3
    assert stats.messages_thinned == 75


def test_events_are_never_thinned():
    with LiveView("127.0.0.1", 0, max_topic_rate_hz=25.0) as view:
        for i in range(4):  # four safety events in one cycle (one log time)
            view.log("/safety/events", "json", "Event", SCHEMA, json.dumps({"i": i}).encode(), 5_000_000)
        stats = view.stats()
    assert stats.messages_served == 4 and stats.messages_thinned == 0
