"""A subscriber of the Foxglove WebSocket protocol (``foxglove.sdk.v1``) over ``websockets``: what the tests
and the live-view bench use to watch `offroad run --live` / `offroad demo --live` as Foxglove does.

It reads the server's ``serverInfo`` and ``advertise`` operations (JSON text frames), subscribes to every
advertised channel (or the given topics), and collects the binary ``MessageData`` frames: opcode 1, the
subscription id (uint32 LE), the log time (uint64 LE ns), then the message bytes.

foxglove-sdk 0.30's server can answer a subscribe that follows a channel's ``advertise`` at once with the
status "Unknown channel ID: N" (it sends the advertisement before it registers the channel for that client),
and then never serves that channel. The client subscribes again, ``RESUBSCRIBE_AFTER_S`` later, up to
``RESUBSCRIBE_TRIES`` times, and counts the refusals (``Received.subscribe_refusals``).
"""

from __future__ import annotations

import asyncio
import json
import re
import struct
import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field

import websockets

from foundation.mcap.live_view import SUBPROTOCOL
MESSAGE_DATA = 1
_HEADER = struct.Struct("<BIQ")
RESUBSCRIBE_AFTER_S = 0.05
RESUBSCRIBE_TRIES = 20
_UNKNOWN_CHANNEL = re.compile(r"Unknown channel ID: (\d+)")


@dataclass
class Received:
    """What a client saw: the advertised channels by id and the messages by topic (log time ns, bytes)."""

    server_name: str = ""
    channels: dict[int, dict] = field(default_factory=dict)
    subscribed: set[str] = field(default_factory=set)  # the topics subscribed to so far
    subscribe_refusals: int = 0  # "Unknown channel ID" answers to a subscribe (each one subscribed again)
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
    retry_at: dict[int, float] = {}  # channel id → when to subscribe again (its subscribe was refused)
    tries: dict[int, int] = {}
    async with ws:
        end = time.monotonic() + seconds
        while time.monotonic() < end and not (stop is not None and stop.is_set()):
            now = time.monotonic()
            due = [channel_id for channel_id, at in retry_at.items() if at <= now]
            if due:
                for channel_id in due:
                    del retry_at[channel_id]
                await ws.send(json.dumps({"op": "subscribe",
                                          "subscriptions": [{"id": c, "channelId": c} for c in due]}))
            wait = min(0.2, max(0.01, end - now), *(max(0.005, at - now) for at in retry_at.values()))
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=wait)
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
                        retry_at.pop(channel_id, None)
                elif op.get("op") == "status":
                    refused = _UNKNOWN_CHANNEL.search(str(op.get("message", "")))
                    if refused is not None:
                        channel_id = int(refused.group(1))
                        got.subscribe_refusals += 1
                        tries[channel_id] = tries.get(channel_id, 0) + 1
                        if channel_id in subscription_topic and tries[channel_id] <= RESUBSCRIBE_TRIES:
                            retry_at[channel_id] = time.monotonic() + RESUBSCRIBE_AFTER_S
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
