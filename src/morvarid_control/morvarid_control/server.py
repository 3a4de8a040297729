"""The shore link's TCP server: a ``selectors`` loop in one thread, bounded everywhere.

No rclpy: the node hands telemetry, acks and the path in through thread-safe calls
(``broadcast_telemetry``, ``send``, ``set_path``) and takes authenticated, validated
commands out of ``inbound`` (a bounded ``queue.Queue``). The socket loop never blocks
on a client and never waits for the ROS side; the ROS side never waits for a socket.

Design notes: ``docs/design/control.md``, section ``morvarid_control.server``.
"""

from __future__ import annotations

import collections
import errno
import queue
import selectors
import socket
import threading
import time
from dataclasses import dataclass

from . import protocol as P


@dataclass(frozen=True)
class ServerLimits:
    max_clients: int = 16
    max_pending: int = 8
    max_line_bytes: int = 16384
    max_output_bytes: int = 262144
    telemetry_skip_bytes: int = 65536
    message_rate: float = 20.0
    message_burst: float = 40.0
    auth_timeout: float = 10.0
    max_inbound: int = 256
    read_chunk: int = 16384
    send_buffer: int = 65536
    telemetry_without_auth: bool = False
    max_observers: int = 4

    def validate(self) -> None:
        if self.max_clients < 1 or self.max_pending < 1:
            raise ValueError("max_clients and max_pending must be >= 1")
        if self.max_line_bytes < 512:
            raise ValueError("max_line_bytes must be >= 512")
        if not 0 < self.telemetry_skip_bytes < self.max_output_bytes:
            raise ValueError("need 0 < telemetry_skip_bytes < max_output_bytes")
        if not (self.message_rate > 0 and self.message_burst >= 1):
            raise ValueError("message_rate must be > 0 and message_burst >= 1")
        if not self.auth_timeout > 0:
            raise ValueError("auth_timeout must be > 0")
        if self.max_inbound < 1:
            raise ValueError("max_inbound must be >= 1")
        if self.max_observers < 0:
            raise ValueError("max_observers must be >= 0")

    def memory_bound(self) -> int:
        """Bytes the server may buffer at most (inputs, outputs, inbound commands)."""
        per_client = (
            self.max_line_bytes + self.max_output_bytes + self.read_chunk + self.send_buffer
        )
        return self.max_clients * per_client + self.max_inbound * self.max_line_bytes


COUNTERS = (
    "connections",
    "refused",
    "evicted",
    "auth_timeouts",
    "auth_ok",
    "observers_accepted",
    "observers_refused",
    "observer_commands",
    "auth_failed",
    "malformed",
    "bad_type",
    "bad_schema",
    "bad_args",
    "unknown",
    "unauthenticated",
    "bad_mac",
    "replay",
    "rate_limited",
    "too_long",
    "busy",
    "slow_dropped",
    "telemetry_skipped",
    "telemetry_sent",
    "commands",
    "bytes_in",
    "bytes_out",
    "errors_answered",
)


class _Client:
    __slots__ = (
        "id",
        "sock",
        "addr",
        "inbuf",
        "out",
        "out_bytes",
        "session",
        "tokens",
        "refill_t",
        "connected_t",
        "discarding",
        "rate_error_t",
        "closing",
        "writing",
        "observer",
    )

    def __init__(self, cid: int, sock: socket.socket, addr, session, now: float, burst: float):
        self.id = cid
        self.sock = sock
        self.addr = addr
        self.inbuf = bytearray()
        self.out: collections.deque[memoryview] = collections.deque()
        self.out_bytes = 0
        self.session = session
        self.tokens = burst
        self.refill_t = now
        self.connected_t = now
        self.discarding = False
        self.rate_error_t = -1e9
        self.closing = False
        self.writing = False
        self.observer = False  # read-only: telemetry, path and events; never commands


class ShoreServer:
    """The TCP server; ``start()`` binds and runs the loop in a daemon thread."""

    def __init__(
        self,
        limits: ServerLimits,
        secret: bytes | None,
        secret_reason: str,
        command_limits: P.CommandLimits | None = None,
        clock=time.monotonic,
        log=None,
    ):
        limits.validate()
        self.limits = limits
        self.secret = secret
        self.secret_reason = secret_reason
        self.command_limits = command_limits or P.CommandLimits()
        self.clock = clock
        self.log = log or (lambda level, text: None)
        self.inbound: queue.Queue = queue.Queue(maxsize=limits.max_inbound)
        self.counters = dict.fromkeys(COUNTERS, 0)
        self._outbox: collections.deque = collections.deque()
        self._lock = threading.Lock()
        self._clients: dict[int, _Client] = {}
        self._next_id = 1
        self._path: bytes | None = None
        self._sel = selectors.DefaultSelector()
        self._listen: socket.socket | None = None
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._thread: threading.Thread | None = None
        self._running = False
        self.port: int | None = None
        self._snapshot = {"clients": 0, "authenticated": 0, "observers": 0, "buffered": 0}

    # ------------------------------------------------------------------ control
    def start(self, host: str, port: int) -> int:
        """Bind and listen (``port`` 0 picks a free one); returns the bound port."""
        s = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind((host, port))
        s.listen(128)
        s.setblocking(False)
        self._listen = s
        self.port = s.getsockname()[1]
        self._sel.register(s, selectors.EVENT_READ, "listen")
        self._sel.register(self._wake_r, selectors.EVENT_READ, "wake")
        self._running = True
        self._thread = threading.Thread(target=self._run, name="shore-link-io", daemon=True)
        self._thread.start()
        return self.port

    def stop(self, timeout: float = 2.0) -> None:
        self._running = False
        self._wake()
        if self._thread is not None:
            self._thread.join(timeout)
        for c in list(self._clients.values()):
            self._close(c, count=None)
        for s in (self._listen, self._wake_r, self._wake_w):
            if s is not None:
                try:
                    s.close()
                except OSError:
                    pass
        try:
            self._sel.close()
        except (OSError, ValueError):
            pass

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # ------------------------------------------------------------------ ROS side API
    def broadcast_telemetry(self, msg: dict) -> None:
        """Queue one telemetry message for every client allowed to read it."""
        self._post(("telemetry", None, P.encode(msg)))

    def set_path(self, msg: dict) -> None:
        """The current path message: sent now to readers and to every new reader."""
        self._post(("path", None, P.encode(msg)))

    def send(self, client_id: int, msg: dict) -> None:
        """Queue one message (an ack, an event) for one client (dropped if it left)."""
        self._post(("send", client_id, P.encode(msg)))

    def broadcast(self, msg: dict) -> None:
        """Queue one message for every authenticated client."""
        self._post(("broadcast", None, P.encode(msg)))

    def stats(self) -> dict:
        with self._lock:
            out = dict(self.counters)
            out.update(self._snapshot)
        out["memory_bound"] = self.limits.memory_bound()
        return out

    def _post(self, item) -> None:
        self._outbox.append(item)
        self._wake()

    def _wake(self) -> None:
        try:
            self._wake_w.send(b"x")
        except (BlockingIOError, OSError):
            pass  # already awake (buffer full) or closed

    # ------------------------------------------------------------------ loop
    def _run(self) -> None:
        while self._running:
            try:
                events = self._sel.select(timeout=0.2)
            except OSError as exc:  # pragma: no cover - EBADF on shutdown
                if not self._running:
                    break
                self.log("error", f"select failed: {exc}")
                continue
            for key, mask in events:
                try:
                    if key.data == "listen":
                        self._accept()
                    elif key.data == "wake":
                        self._drain_wake()
                    else:
                        c = key.data
                        if mask & selectors.EVENT_READ and not c.closing:
                            self._read(c)
                        if mask & selectors.EVENT_WRITE and c.id in self._clients:
                            self._flush(c)
                except Exception as exc:  # never let one client end the loop
                    self.log("error", f"shore link I/O error: {exc!r}")
                    if isinstance(key.data, _Client):
                        self._close(key.data, count=None)
            self._deliver()
            self._housekeeping()

    def _drain_wake(self) -> None:
        try:
            while self._wake_r.recv(4096):
                pass
        except (BlockingIOError, OSError):
            pass

    def _accept(self) -> None:
        for _ in range(64):  # bounded per loop turn: a connection storm cannot starve reads
            try:
                sock, addr = self._listen.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:
                if exc.errno in (errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM):
                    self.log("warn", f"accept failed: {exc}")
                    return
                raise
            self._inc("connections")
            sock.setblocking(False)
            try:
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                # a small kernel send buffer: a slow client's backlog shows up in our
                # bounded buffer (telemetry skipped, then dropped), not in the kernel's
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, self.limits.send_buffer)
            except OSError:
                pass
            lim = self.limits
            if len(self._clients) >= lim.max_clients:
                self._refuse(sock, "too many clients")
                continue
            pending = [
                c for c in self._clients.values() if not c.session.authenticated and not c.observer
            ]
            if len(pending) >= lim.max_pending:
                oldest = min(pending, key=lambda c: c.connected_t)
                self._send_now(oldest, P.error("evicted: too many unauthenticated connections"))
                self._close(oldest, count="evicted")
            now = self.clock()
            session = P.ServerSession(self.secret)
            c = _Client(self._next_id, sock, addr, session, now, lim.message_burst)
            self._next_id += 1
            self._clients[c.id] = c
            self._sel.register(sock, selectors.EVENT_READ, c)
            enabled = self.secret is not None
            reason = "authenticate to command" if enabled else self.secret_reason
            self._queue(
                c,
                P.encode(
                    P.hello_message(
                        session.nonce,
                        enabled,
                        lim.telemetry_without_auth,
                        reason,
                        observers=lim.max_observers > 0,
                    )
                ),
            )
            if lim.telemetry_without_auth and self._path is not None:
                self._queue(c, self._path)
            self._update_snapshot()

    def _refuse(self, sock: socket.socket, reason: str) -> None:
        self._inc("refused")
        try:
            sock.send(P.encode(P.error(reason)))
        except OSError:
            pass
        sock.close()

    def _read(self, c: _Client) -> None:
        try:
            data = c.sock.recv(self.limits.read_chunk)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            self._close(c, count=None)
            return
        if not data:
            self._close(c, count=None)
            return
        self._inc("bytes_in", len(data))
        buf = c.inbuf
        buf += data
        lim = self.limits.max_line_bytes
        while True:
            nl = buf.find(b"\n")
            if nl < 0:
                if len(buf) > lim:
                    if not c.discarding:
                        self._inc("too_long")
                        self._reply_error(c, f"line longer than {lim} bytes: discarded")
                    c.discarding = True
                    del buf[:]
                break
            line = bytes(buf[:nl])
            del buf[: nl + 1]
            if c.discarding:
                c.discarding = False
                continue
            if len(line) > lim:
                self._inc("too_long")
                self._reply_error(c, f"line longer than {lim} bytes: discarded")
                continue
            if not line.strip():
                continue
            if not self._take_token(c):
                continue
            self._handle(c, line)
            if c.closing or c.id not in self._clients:
                break

    def _take_token(self, c: _Client) -> bool:
        now = self.clock()
        lim = self.limits
        c.tokens = min(lim.message_burst, c.tokens + (now - c.refill_t) * lim.message_rate)
        c.refill_t = now
        if c.tokens >= 1.0:
            c.tokens -= 1.0
            return True
        self._inc("rate_limited")
        if now - c.rate_error_t >= 1.0:
            c.rate_error_t = now
            self._reply_error(c, f"rate limit: at most {lim.message_rate:g} messages/s")
        return False

    def _handle(self, c: _Client, line: bytes) -> None:
        try:
            msg = P.decode(line)
        except P.ProtocolError as exc:
            self._inc(exc.kind)
            self._reply_error(c, exc.reason)
            return
        kind = msg["type"]
        if kind == "auth":
            try:
                reply = c.session.authenticate(msg)
            except P.ProtocolError as exc:
                self._inc(exc.kind)
                if exc.kind == "auth_failed":
                    self._queue(
                        c,
                        P.encode({"schema": P.SCHEMA, "type": "auth_failed", "reason": exc.reason}),
                    )
                    n = self.counters.get("auth_failed", 0)
                    if n <= 10 or n % 100 == 0:  # an attack must not flood the log
                        self.log(
                            "warn",
                            f"client {c.addr[0]}:{c.addr[1]} failed to authenticate: "
                            f"{exc.reason} ({n} failures so far)",
                        )
                    if self.secret is not None:
                        c.closing = True  # one attempt per connection
                        self._flush(c)
                else:
                    self._reply_error(c, exc.reason)
                return
            self._inc("auth_ok")
            c.observer = False  # authenticated now: it may command
            self._queue(c, P.encode(reply))
            if self._path is not None:
                self._queue(c, self._path)
            self.log("info", f"client {c.addr[0]}:{c.addr[1]} authenticated")
            self._update_snapshot()
            return
        if kind == "ping":
            self._queue(c, P.encode({"schema": P.SCHEMA, "type": "pong", "id": P.command_id(msg)}))
            return
        if kind == "observe":
            self._observe(c)
            return
        if kind != "cmd":
            self._inc("bad_type")
            self._reply_error(c, f"unknown message type {kind[:40]!r}: auth, observe, cmd, ping")
            return
        if c.observer and not c.session.authenticated:
            self._inc("observer_commands")
            self._queue(
                c,
                P.encode(
                    P.ack(
                        _peek_id(msg.get("body")) if isinstance(msg.get("body"), str) else None,
                        None,
                        False,
                        "read-only observer: commands need authentication with the secret",
                    )
                ),
            )
            return
        cmd_id = None
        name = None
        if self.secret is None:
            self._inc("unauthenticated")
            self._queue(c, P.encode(P.ack(None, None, False, self.secret_reason)))
            return
        try:
            body = c.session.open_command(msg)
            cmd_id = P.command_id(body)
            name, args = P.validate_command(body, self.command_limits)
        except P.ProtocolError as exc:
            self._inc(exc.kind)
            self._inc("errors_answered")
            raw = msg.get("body") if c.session.authenticated else None
            if cmd_id is None and isinstance(raw, str) and exc.kind != "bad_mac":
                cmd_id = _peek_id(raw)
            self._queue(c, P.encode(P.ack(cmd_id, name, False, exc.reason)))
            return
        if name == "ping":
            self._queue(c, P.encode(P.ack(cmd_id, name, True, "pong")))
            return
        if name == "get_path":
            if self._path is None:
                self._queue(c, P.encode(P.ack(cmd_id, name, False, "no plan yet")))
            else:
                self._queue(c, P.encode(P.ack(cmd_id, name, True, "path follows")))
                self._queue(c, self._path)
            return
        try:
            self.inbound.put_nowait((c.id, cmd_id, name, args))
        except queue.Full:
            self._inc("busy")
            self._queue(c, P.encode(P.ack(cmd_id, name, False, "busy: too many commands queued")))
            return
        self._inc("commands")

    def _observe(self, c: _Client) -> None:
        """Make ``c`` a read-only observer, if there is room (else it is closed)."""
        lim = self.limits
        if c.observer or c.session.authenticated:
            self._queue(c, P.encode(P.observe_ok(lim.max_observers, c.session.authenticated)))
            return
        observers = sum(
            1 for o in self._clients.values() if o.observer and not o.session.authenticated
        )
        if observers >= lim.max_observers:
            self._inc("observers_refused")
            why = (
                "read-only observers are disabled here (max_observers 0)"
                if lim.max_observers == 0
                else f"observer limit reached ({lim.max_observers} observers)"
            )
            self._queue(c, P.encode(P.error(why)))
            c.closing = True
            self._flush(c)
            return
        c.observer = True
        self._inc("observers_accepted")
        self._queue(c, P.encode(P.observe_ok(lim.max_observers, False)))
        if self._path is not None:
            self._queue(c, self._path)
        self.log("info", f"client {c.addr[0]}:{c.addr[1]} observes (read-only)")
        self._update_snapshot()

    def _reply_error(self, c: _Client, reason: str) -> None:
        self._inc("errors_answered")
        self._queue(c, P.encode(P.error(reason)))

    # ------------------------------------------------------------------ output
    def _readers(self):
        ro = self.limits.telemetry_without_auth
        return [
            c
            for c in self._clients.values()
            if not c.closing and (ro or c.observer or c.session.authenticated)
        ]

    def _deliver(self) -> None:
        n = len(self._outbox)
        for _ in range(n):
            try:
                kind, target, data = self._outbox.popleft()
            except IndexError:
                break
            if kind == "telemetry":
                for c in self._readers():
                    self._queue(c, data, telemetry=True)
            elif kind == "path":
                self._path = data
                for c in self._readers():
                    self._queue(c, data)
            elif kind == "send":
                c = self._clients.get(target)
                if c is not None and not c.closing:
                    self._queue(c, data)
            elif kind == "broadcast":
                for c in list(self._clients.values()):
                    if (c.session.authenticated or c.observer) and not c.closing:
                        self._queue(c, data)
        self._update_snapshot()

    def _queue(self, c: _Client, data: bytes, telemetry: bool = False) -> None:
        if c.id not in self._clients:
            return
        lim = self.limits
        if telemetry and c.out_bytes > lim.telemetry_skip_bytes:
            self._inc("telemetry_skipped")
            return
        if c.out_bytes + len(data) > lim.max_output_bytes:
            self.log("warn", f"client {c.addr[0]}:{c.addr[1]} too slow: disconnected")
            self._close(c, count="slow_dropped")
            return
        c.out.append(memoryview(data))
        c.out_bytes += len(data)
        if telemetry:
            self._inc("telemetry_sent")
        self._flush(c)

    def _send_now(self, c: _Client, msg: dict) -> None:
        try:
            c.sock.send(P.encode(msg))
        except OSError:
            pass

    def _flush(self, c: _Client) -> None:
        while c.out:
            chunk = c.out[0]
            try:
                n = c.sock.send(chunk)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                self._close(c, count=None)
                return
            self._inc("bytes_out", n)
            c.out_bytes -= n
            if n == len(chunk):
                c.out.popleft()
            else:
                c.out[0] = chunk[n:]
                break
        want_write = bool(c.out)
        if want_write != c.writing:
            c.writing = want_write
            ev = selectors.EVENT_READ | (selectors.EVENT_WRITE if want_write else 0)
            try:
                self._sel.modify(c.sock, ev, c)
            except (KeyError, ValueError, OSError):
                pass
        if c.closing and not c.out:
            self._close(c, count=None)

    def _close(self, c: _Client, count: str | None) -> None:
        if self._clients.pop(c.id, None) is None:
            return
        if count:
            self._inc(count)
        try:
            self._sel.unregister(c.sock)
        except (KeyError, ValueError, OSError):
            pass
        try:
            c.sock.close()
        except OSError:
            pass
        c.out.clear()
        c.out_bytes = 0
        c.inbuf = bytearray()
        if c.session.authenticated:
            try:
                self.inbound.put_nowait((c.id, None, "_disconnected", {}))
            except queue.Full:
                pass
        self._update_snapshot()

    def _housekeeping(self) -> None:
        lim = self.limits
        now = self.clock()
        if lim.telemetry_without_auth:
            return
        for c in list(self._clients.values()):
            if c.observer:
                continue  # observers stay: they can only read
            if not c.session.authenticated and now - c.connected_t > lim.auth_timeout:
                self._send_now(c, P.error(f"not authenticated within {lim.auth_timeout:g} s"))
                self._close(c, count="auth_timeouts")

    # ------------------------------------------------------------------ counters
    def _inc(self, name: str, n: int = 1) -> None:
        with self._lock:
            self.counters[name] = self.counters.get(name, 0) + n

    def _update_snapshot(self) -> None:
        clients = list(self._clients.values())
        snap = {
            "clients": len(clients),
            "authenticated": sum(1 for c in clients if c.session.authenticated),
            "observers": sum(1 for c in clients if c.observer and not c.session.authenticated),
            "buffered": sum(c.out_bytes + len(c.inbuf) for c in clients),
        }
        with self._lock:
            self._snapshot = snap


def _peek_id(raw: str):
    import json

    try:
        return P.command_id(json.loads(raw))
    except (ValueError, RecursionError):
        return None
