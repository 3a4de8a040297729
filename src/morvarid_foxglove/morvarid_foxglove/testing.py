"""Test support: a Foxglove WebSocket client (aiohttp) and a protobuf decoder.

``FoxgloveClient`` speaks the Foxglove WebSocket protocol as Foxglove and Lichtblick do:
subprotocol ``foxglove.sdk.v1`` (the SDK's name for ``foxglove.websocket.v1``, the same
messages; both are offered), JSON ``serverInfo`` / ``advertise`` in, ``subscribe`` out,
and binary message-data frames (opcode 1, uint32 subscription id, uint64 log time ns,
payload, little-endian). ``decode`` turns a payload into a protobuf message with the
schema the server advertised (a FileDescriptorSet, base64), as those apps do.
"""

from __future__ import annotations

import base64
import json
import math
import struct

import aiohttp
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

# a made-up morvarid.plan/1 plan (SIMULATED): two 40 m lines 15 m apart, ENU in the datum
PLAN = {
    "schema": "morvarid.plan/1",
    "datum": {"lat": 36.8565, "lon": 53.369, "alt": 0.0},
    "lines": [
        {"index": 1, "start": [0.0, 0.0], "end": [40.0, 0.0], "direction": 0.0},
        {"index": 2, "start": [40.0, 15.0], "end": [0.0, 15.0], "direction": math.pi},
    ],
    "points": [[float(e), 0.0] for e in range(0, 41, 5)]
    + [[float(e), 15.0] for e in range(40, -1, -5)],
}
SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")


def message_class(schema_name: str, schema: bytes):
    """The protobuf class of ``schema_name`` in a serialized FileDescriptorSet."""
    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(schema).file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


class FoxgloveClient:
    def __init__(self, url: str):
        self.url = url
        self.protocol: str | None = None
        self.server_info: dict = {}
        self.channels: dict[str, dict] = {}  # topic -> advertised channel
        self._subs: dict[int, str] = {}  # subscription id -> topic
        self._classes: dict[str, type] = {}

    async def __aenter__(self) -> FoxgloveClient:
        self._session = aiohttp.ClientSession()
        self.ws = await self._session.ws_connect(self.url, protocols=SUBPROTOCOLS)
        self.protocol = self.ws.protocol
        return self

    async def __aexit__(self, *exc) -> None:
        await self.ws.close()
        await self._session.close()

    def _on_text(self, data: str) -> None:
        msg = json.loads(data)
        if msg.get("op") == "serverInfo":
            self.server_info = msg
        elif msg.get("op") == "advertise":
            for ch in msg["channels"]:
                self.channels[ch["topic"]] = ch

    async def advertised(self, topics, timeout: float = 20.0) -> None:
        """Read until every topic of ``topics`` is advertised."""
        while not set(topics) <= set(self.channels):
            m = await self.ws.receive(timeout=timeout)
            if m.type != aiohttp.WSMsgType.TEXT:
                raise AssertionError(f"the server closed or sent {m.type} before advertising")
            self._on_text(m.data)

    async def subscribe(self, *topics: str) -> None:
        subs = []
        for topic in topics:
            sid = len(self._subs) + 1
            self._subs[sid] = topic
            subs.append({"id": sid, "channelId": self.channels[topic]["id"]})
        await self.ws.send_str(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def decode(self, topic: str, payload: bytes):
        ch = self.channels[topic]
        assert ch["encoding"] == "protobuf" and ch["schemaEncoding"] == "protobuf", ch
        cls = self._classes.get(topic)
        if cls is None:
            cls = self._classes[topic] = message_class(
                ch["schemaName"], base64.b64decode(ch["schema"])
            )
        return cls.FromString(payload)

    async def next_message(self, timeout: float = 20.0):
        """(topic, log time ns, decoded message) of the next message-data frame."""
        while True:
            m = await self.ws.receive(timeout=timeout)
            if m.type == aiohttp.WSMsgType.TEXT:
                self._on_text(m.data)
                continue
            if m.type != aiohttp.WSMsgType.BINARY:
                raise AssertionError(f"the Foxglove server closed the socket ({m.type})")
            if m.data[0] != 1:  # not message data (time, service responses...)
                continue
            sid, log_time = struct.unpack_from("<IQ", m.data, 1)
            topic = self._subs[sid]
            return topic, log_time, self.decode(topic, m.data[13:])
