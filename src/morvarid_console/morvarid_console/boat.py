"""The console's connection to the boat: ``morvarid.shore/1`` over asyncio streams.

Connects, answers the boat's challenge with the shared secret (``ClientSession`` of
morvarid_control.protocol; the secret stays in this process), checks the boat's proof,
then reads lines: every message goes to ``on_message(msg, line)`` (the page relay) and
acks resolve the command that waits for them. A dropped link is retried every
``retry`` s; a refused secret is fatal (``SecretRefused``): retrying cannot fix it.
"""

from __future__ import annotations

import asyncio
import json
import time

from morvarid_control import protocol as P


class SecretRefused(RuntimeError):
    """The boat refused our secret, or could not prove it knows it."""


class BoatLink:
    def __init__(self, host: str, port: int, secret: bytes, on_message, on_state, retry=1.0):
        self.host, self.port, self.secret = host, port, secret
        self.on_message, self.on_state = on_message, on_state
        self.retry = retry
        self.connected = False
        self.last_rx: float | None = None  # monotonic time of the last telemetry
        self.hello: dict = {}
        self.reason = "connecting"
        self._writer: asyncio.StreamWriter | None = None
        self._session: P.ClientSession | None = None
        self._waiting: dict = {}  # command id -> future of its ack
        self.connects = 0

    def age(self) -> float | None:
        return None if self.last_rx is None else time.monotonic() - self.last_rx

    async def run(self) -> None:
        """Connect and serve until cancelled; raises SecretRefused."""
        while True:
            try:
                await self._session_once()
                self.reason = "the boat closed the link"
            except (OSError, asyncio.IncompleteReadError, P.ProtocolError) as exc:
                self.reason = f"link down: {exc}"
            self._down()
            await asyncio.sleep(self.retry)

    def _down(self) -> None:
        was = self.connected
        self.connected = False
        self._writer = None
        for fut in self._waiting.values():
            if not fut.done():
                fut.set_result(P.ack(None, None, False, "the link to the boat dropped"))
        self._waiting.clear()
        if was:
            self.on_state()

    async def _session_once(self) -> None:
        reader, writer = await asyncio.wait_for(
            asyncio.open_connection(self.host, self.port, limit=1 << 22), 10.0
        )
        try:
            hello = P.decode(await asyncio.wait_for(reader.readline(), 10.0))
            if hello.get("type") != "hello":
                raise P.ProtocolError(f"expected hello, got {hello.get('type')!r}")
            session = P.ClientSession(self.secret)
            writer.write(P.encode(session.auth_message(hello)))
            while True:
                msg = P.decode(await asyncio.wait_for(reader.readline(), 10.0))
                if msg["type"] == "auth_ok":
                    try:
                        session.accept(msg)
                    except P.ProtocolError as exc:
                        raise SecretRefused(str(exc)) from None
                    break
                if msg["type"] in ("auth_failed", "error"):
                    raise SecretRefused(f"the boat refused the secret: {msg.get('reason')}")
            self.hello, self._session, self._writer = hello, session, writer
            self.connected = True
            self.connects += 1
            self.reason = "connected"
            self.on_state()
            while True:
                line = await reader.readline()
                if not line:
                    return
                try:
                    msg = P.decode(line)
                except P.ProtocolError:
                    continue
                if msg["type"] == "telemetry":
                    self.last_rx = time.monotonic()
                elif msg["type"] == "ack":
                    fut = self._waiting.pop(msg.get("id"), None)
                    if fut is not None and not fut.done():
                        fut.set_result(msg)
                self.on_message(msg, line)
        finally:
            writer.close()

    async def command(self, name: str, args: dict, timeout: float = 20.0) -> dict:
        """Sign and send one command; the boat's ack (or a refusal saying why)."""
        if not self.connected or self._writer is None or self._session is None:
            return P.ack(None, name, False, f"no link to the boat ({self.reason})")
        msg = self._session.command(name, **args)
        cid = json.loads(msg["body"])["id"]
        fut = asyncio.get_running_loop().create_future()
        self._waiting[cid] = fut
        self._writer.write(P.encode(msg))
        try:
            return await asyncio.wait_for(fut, timeout)
        except TimeoutError:
            self._waiting.pop(cid, None)
            return P.ack(cid, name, False, f"no answer from the boat within {timeout:g} s")
