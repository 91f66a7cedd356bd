"""A subscriber of the Foxglove WebSocket protocol (``foxglove.sdk.v1``) over ``websockets``: what the tests
and the live-view bench use to watch `offroad run --live` / `offroad demo --live` as Foxglove does.

It reads the server's ``serverInfo`` and ``advertise`` operations (JSON text frames), subscribes to every
advertised channel (or the given topics), and collects the binary ``MessageData`` frames: opcode 1, the
subscription id (uint32 LE), the log time (uint64 LE ns), then the message bytes.
"""

from __future__ import annotations

import asyncio
import json
import struct
import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field

import websockets

from foundation.mcap.live_view import SUBPROTOCOL
MESSAGE_DATA = 1
_HEADER = struct.Struct("<BIQ")


@dataclass
class Received:
    """What a client saw: the advertised channels by id and the messages by topic (log time ns, bytes)."""

    server_name: str = ""
    channels: dict[int, dict] = field(default_factory=dict)
    subscribed: set[str] = field(default_factory=set)  # the topics subscribed to so far
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=lambda: defaultdict(list))

    def topics(self) -> set[str]:
        return {c["topic"] for c in self.channels.values()}


async def watch(url: str, seconds: float, topics: set[str] | None = None, stop: threading.Event | None = None,
                connect_timeout_s: float = 10.0, got: Received | None = None) -> Received:
    """Connect to ``url``, subscribe to ``topics`` (all when None) as they are advertised, and collect for
    ``seconds`` (or until ``stop`` is set) into ``got`` (a new one when None), which is returned."""
    got = Received() if got is None else got
    subscription_topic: dict[int, str] = {}
    deadline_connect = time.monotonic() + connect_timeout_s
    while True:
        try:
            ws = await websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None)
            break
        except OSError:
            if time.monotonic() > deadline_connect:
                raise
            await asyncio.sleep(0.1)
    async with ws:
        end = time.monotonic() + seconds
        while time.monotonic() < end and not (stop is not None and stop.is_set()):
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=min(0.2, max(0.01, end - time.monotonic())))
            except asyncio.TimeoutError:
                continue
            except websockets.ConnectionClosed:  # the server stopped (its run ended): what came is the result
                break
            if isinstance(frame, str):
                op = json.loads(frame)
                if op.get("op") == "serverInfo":
                    got.server_name = op.get("name", "")
                elif op.get("op") == "advertise":
                    wanted = []
                    for channel in op["channels"]:
                        got.channels[channel["id"]] = channel
                        if topics is None or channel["topic"] in topics:
                            subscription_topic[channel["id"]] = channel["topic"]
                            wanted.append({"id": channel["id"], "channelId": channel["id"]})
                    if wanted:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": wanted}))
                        got.subscribed.update(subscription_topic[w["channelId"]] for w in wanted)
                elif op.get("op") == "unadvertise":
                    for channel_id in op.get("channelIds", []):
                        got.channels.pop(channel_id, None)
            elif frame and frame[0] == MESSAGE_DATA:
                _, subscription, log_ns = _HEADER.unpack_from(frame)
                topic = subscription_topic.get(subscription)
                if topic is not None:
                    got.messages[topic].append((log_ns, bytes(frame[_HEADER.size:])))
    return got


class BackgroundWatcher:
    """``watch`` on a thread of its own, for a test or bench whose main thread drives the run."""

    def __init__(self, url: str, seconds: float, topics: set[str] | None = None):
        self._stop = threading.Event()
        self.received = Received()  # filled while it watches
        self.result: Received | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(url, seconds, topics), name="live-client",
                                        daemon=True)
        self._thread.start()

    def _run(self, url: str, seconds: float, topics: set[str] | None) -> None:
        try:
            self.result = asyncio.run(watch(url, seconds, topics, self._stop, got=self.received))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller by stop()
            self.error = exc

    def wait_subscribed(self, topics: set[str], timeout_s: float = 30.0) -> None:
        """Block until the client has subscribed to every one of ``topics`` (TimeoutError after ``timeout_s``)."""
        deadline = time.monotonic() + timeout_s
        while not topics <= self.received.subscribed:
            if self.error is not None:
                raise self.error
            if time.monotonic() > deadline:
                raise TimeoutError(f"the live client subscribed to {sorted(self.received.subscribed)} in "
                                   f"{timeout_s:g} s, not {sorted(topics)}")
            time.sleep(0.02)

    def stop(self, timeout_s: float = 10.0) -> Received:
        """Stop watching and return what was received (raises what the client raised)."""
        self._stop.set()
        self._thread.join(timeout_s)
        if self.error is not None:
            raise self.error
        if self.result is None:
            raise TimeoutError("the live client did not stop")
        return self.result


def main(argv: list[str] | None = None) -> int:
    """``python -m lab.viewer.live_client URL SECONDS``: watch, then print the messages received per topic as
    JSON (a client in a process of its own, as Foxglove is, for the live-view bench)."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("url")
    ap.add_argument("seconds", type=float)
    args = ap.parse_args(argv)
    got = asyncio.run(watch(args.url, args.seconds))
    print(json.dumps({topic: len(messages) for topic, messages in sorted(got.messages.items())}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
