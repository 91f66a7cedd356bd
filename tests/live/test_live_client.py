"""lab/viewer/live_client.py against a server that refuses a subscribe as foxglove-sdk 0.30 can ("Unknown
channel ID: N" for a channel it has just advertised): the client subscribes again and gets the channel's
messages. The server is a real ``websockets`` server speaking the protocol's JSON and binary frames."""

from __future__ import annotations

import asyncio
import json
import struct

import websockets

from foundation.mcap.live_view import SUBPROTOCOL
from lab.viewer.live_client import RESUBSCRIBE_AFTER_S, watch


async def _refusing_server(refusals: int, messages: int):
    """Advertise channel 7 (/x); answer the first ``refusals`` subscribes with the SDK's status, then serve
    ``messages`` MessageData frames (log times 1..messages) to the subscription."""
    seen: list[dict] = []

    async def handler(ws):
        await ws.send(json.dumps({"op": "serverInfo", "name": "refusing", "capabilities": []}))
        await ws.send(json.dumps({"op": "advertise", "channels": [
            {"id": 7, "topic": "/x", "encoding": "json", "schemaName": "x", "schema": "{}"}]}))
        async for text in ws:
            op = json.loads(text)
            seen.append(op)
            if op["op"] != "subscribe":
                continue
            if sum(o["op"] == "subscribe" for o in seen) <= refusals:
                await ws.send(json.dumps({"op": "status", "level": 2, "message": "Unknown channel ID: 7"}))
                continue
            subscription = op["subscriptions"][0]["id"]
            for t in range(1, messages + 1):
                await ws.send(struct.pack("<BIQ", 1, subscription, t) + b'{"a":1}')

    server = await websockets.serve(handler, "127.0.0.1", 0, subprotocols=[SUBPROTOCOL])
    return server, seen


def test_a_refused_subscribe_is_made_again_and_the_channel_arrives():
    async def scenario():
        server, seen = await _refusing_server(refusals=2, messages=5)
        port = server.sockets[0].getsockname()[1]
        try:
            got = await watch(f"ws://127.0.0.1:{port}", seconds=1.0)
        finally:
            server.close()
            await server.wait_closed()
        return got, seen

    got, seen = asyncio.run(scenario())
    # two refusals, then the third subscribe is served: 3 subscribes, each of channel 7; 1 s ≫ 2 × 50 ms
    assert RESUBSCRIBE_AFTER_S == 0.05
    assert [o["subscriptions"] for o in seen if o["op"] == "subscribe"] == [[{"id": 7, "channelId": 7}]] * 3
    assert got.subscribe_refusals == 2
    assert [t for t, _ in got.messages["/x"]] == [1, 2, 3, 4, 5]
