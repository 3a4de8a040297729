"""``morvarid shore HOST:PORT``: a terminal office client for the shore link.

Design notes: ``docs/design/control.md``, section ``morvarid_control.shore_client``.
"""

from __future__ import annotations

import argparse
import json
import socket
import sys
import threading
import time
from pathlib import Path

from . import protocol as P


class ShoreClient:
    """A blocking client for scripts and tests (one socket, line-buffered reads)."""

    def __init__(self, host: str, port: int, timeout: float = 5.0):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.sock.settimeout(timeout)
        self._buf = bytearray()
        self.hello = self.recv()
        if self.hello.get("type") != "hello":
            raise P.ProtocolError(f"expected hello, got {self.hello.get('type')!r}")
        self.session: P.ClientSession | None = None
        self.backlog: list[dict] = []

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send(self, msg: dict) -> None:
        self.sock.sendall(P.encode(msg))

    def send_raw(self, data: bytes) -> None:
        self.sock.sendall(data)

    def recv_until(self, pred, timeout: float = 5.0) -> tuple[dict | None, list[dict]]:
        """The first message ``pred`` accepts within ``timeout`` s (None if none came or
        the server closed), with every message read on the way."""
        end = time.monotonic() + timeout
        seen: list[dict] = []
        while time.monotonic() < end:
            try:
                m = self.recv(timeout=max(0.01, end - time.monotonic()))
            except (TimeoutError, ConnectionError):
                break
            seen.append(m)
            if pred(m):
                return m, seen
        return None, seen

    def recv(self, timeout: float | None = None) -> dict:
        """The next message (socket.timeout when none comes in time)."""
        if timeout is not None:
            self.sock.settimeout(timeout)
        while True:
            nl = self._buf.find(b"\n")
            if nl >= 0:
                line = bytes(self._buf[:nl])
                del self._buf[: nl + 1]
                return P.decode(line)
            data = self.sock.recv(65536)
            if not data:
                raise ConnectionError("the server closed the connection")
            self._buf += data

    def authenticate(self, secret: bytes) -> dict:
        """Challenge-response; returns auth_ok, raises ProtocolError with the reason."""
        self.session = P.ClientSession(secret)
        self.send(self.session.auth_message(self.hello))
        while True:
            msg = self.recv()
            kind = msg.get("type")
            if kind == "auth_ok":
                self.session.accept(msg)
                return msg
            if kind in ("auth_failed", "error"):
                raise P.ProtocolError(f"authentication refused: {msg.get('reason')}")
            self.backlog.append(msg)

    def observe(self) -> dict:
        """Watch read-only (no secret needed): returns observe_ok, raises ProtocolError."""
        self.send(P.observe_message())
        while True:
            msg = self.recv()
            kind = msg.get("type")
            if kind == "observe_ok":
                return msg
            if kind == "error":
                raise P.ProtocolError(f"read-only observing refused: {msg.get('reason')}")
            self.backlog.append(msg)

    def command(self, cmd: str, wait: bool = True, timeout: float = 15.0, **args) -> dict | None:
        """Send a signed command; with ``wait``, return its ack (other messages kept)."""
        if self.session is None:
            raise P.ProtocolError("authenticate first")
        msg = self.session.command(cmd, **args)
        cid = json.loads(msg["body"])["id"]
        self.send(msg)
        if not wait:
            return None
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no ack for {cmd} within {timeout:g} s")
            m = self.recv(timeout=left)
            if m.get("type") == "ack" and m.get("id") == cid:
                return m
            self.backlog.append(m)
            del self.backlog[:-1000]


class MessageCollector:
    """Collect every message a ShoreClient receives, in a background thread.

    For programs (and tests) that send commands while telemetry keeps arriving:
    ``wait(pred, timeout)`` returns the first collected message ``pred`` accepts.
    """

    def __init__(self, client: ShoreClient, poll: float = 0.2):
        self.client = client
        self.msgs: list[dict] = []
        self._poll = poll
        self._stop = threading.Event()
        self._th = threading.Thread(target=self._run, daemon=True)
        self._th.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.msgs.append(self.client.recv(timeout=self._poll))
            except TimeoutError:
                continue
            except (OSError, ConnectionError, P.ProtocolError):
                break

    def wait(self, pred, timeout: float = 10.0) -> dict | None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for m in list(self.msgs):
                if pred(m):
                    return m
            time.sleep(0.01)
        return None

    def telemetry(self) -> list[dict]:
        return [m for m in list(self.msgs) if m.get("type") == "telemetry"]

    def stop(self) -> None:
        self._stop.set()
        self._th.join(5.0)


def _parse_address(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not (sep and port.isdigit()) and Path(text).exists():
        from .shore_info import connect_address, read_info

        info = read_info(text)
        return connect_address(info), int(info["port"])
    if not sep or not port.isdigit():
        raise ValueError(
            f"address must be HOST:PORT or a run directory with shore.json, got {text!r}"
        )
    return host.strip("[]") or "127.0.0.1", int(port)


def _run_secret(address: str) -> bytes | None:
    """The secret a run generated, when ``address`` is its run directory or shore.json."""
    if not Path(address).exists():
        return None
    from .shore_info import read_info

    try:
        secret = read_info(address).get("secret")
    except ValueError:
        return None
    return secret.encode() if isinstance(secret, str) and secret else None


def load_mission(path: str) -> dict:
    """A mission file (JSON or YAML) as the ``mission`` command's arguments."""
    text = Path(path).read_text()
    try:
        data = json.loads(text)
    except ValueError:
        import yaml

        data = yaml.safe_load(text)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a mission file is a mapping")
    data = data.get("mission", data) if isinstance(data.get("mission"), dict) else data
    if data.get("frame", "geodetic") != "geodetic":
        raise ValueError(f"{path}: the shore link takes geodetic corners ([lat, lon])")
    args = {k: data[k] for k in ("corners", "line_spacing", "point_spacing", "speed") if k in data}
    for k in P.MISSION_OPTIONAL:
        if data.get(k) is not None:
            args[k] = data[k]
    name, norm = P.validate_command({"cmd": "mission", **args})
    return norm


def _format(msg: dict) -> str:
    kind = msg.get("type")
    if kind == "telemetry":
        d = msg.get("depth") or {}

        def f(x, nd=1):
            return "-" if x is None else f"{x:.{nd}f}"

        line = f"{msg.get('line')}/{msg.get('lines')}" if msg.get("lines") else "-"
        fs = ",".join(msg.get("failsafes") or []) or "-"
        return (
            f"#{msg.get('seq')} t={f(msg.get('t'))} {msg.get('mode') or '-':6s} "
            f"lat={f(msg.get('lat'), 7)} lon={f(msg.get('lon'), 7)} "
            f"hdg={f(msg.get('heading'))} v={f(msg.get('speed'), 2)} "
            f"depth={f(d.get('port'), 2)}/{f(d.get('center'), 2)}/{f(d.get('stbd'), 2)} "
            f"T={f(msg.get('water_temp'))} bat={f(msg.get('battery_voltage'))}V "
            f"line={line} cte={f(msg.get('cte'), 2)} fs={fs}"
            + (" SIMULATED" if msg.get("simulated") else "")
        )
    if kind == "path":
        return (
            f"path #{msg.get('path_id')}: {len(msg.get('lines') or [])} lines, "
            f"{msg.get('n_points')} points"
        )
    if kind == "ack":
        state = "ok" if msg.get("ok") else "REFUSED"
        return f"ack {msg.get('cmd')} [{msg.get('id')}] {state}: {msg.get('reason')}"
    return json.dumps(msg)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="morvarid shore", description="Terminal client for the boat's shore link"
    )
    p.add_argument(
        "address",
        help="HOST:PORT of the boat's shore link (e.g. 127.0.0.1:7788), or a run directory "
        "(or its shore.json) of `morvarid launch sim`: its port and generated secret",
    )
    p.add_argument("--secret-file", default=None, help=f"shared secret file (else ${P.ENV_SECRET})")
    p.add_argument("--mission", default=None, help="send this mission file (JSON or YAML)")
    p.add_argument("--start", action="store_true", help="send start (after the mission's ack)")
    p.add_argument(
        "--command",
        action="append",
        default=[],
        metavar="CMD[=MODE]",
        help="send a command: start, pause, resume, abort, set_mode=hold ...",
    )
    p.add_argument("--once", action="store_true", help="exit after the commands' acks")
    p.add_argument("--count", type=int, default=None, help="exit after N telemetry messages")
    p.add_argument("--timeout", type=float, default=15.0, help="s to wait for each ack")
    p.add_argument("--json", action="store_true", help="print raw JSON lines")
    p.add_argument(
        "--read-only",
        action="store_true",
        help="watch as a read-only observer: telemetry, no commands, no secret needed",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        host, port = _parse_address(args.address)
        mission = load_mission(args.mission) if args.mission else None
    except (ValueError, OSError, P.ProtocolError) as exc:
        print(f"morvarid shore: {exc}", file=sys.stderr)
        return 2
    commands = []
    for c in args.command:
        name, _, value = c.partition("=")
        if name not in P.COMMANDS or name in ("mission", "preview", "gui_thrust"):
            print(f"morvarid shore: unknown command {name!r}", file=sys.stderr)
            return 2
        commands.append((name, {"mode": value} if name == "set_mode" else {}))
    if args.start:
        commands.append(("start", {}))
    secret = None
    if args.read_only and (commands or mission):
        print("morvarid shore: --read-only sends no command", file=sys.stderr)
        return 2
    if not args.read_only:
        secret, reason = P.load_secret(args.secret_file or "")
        if secret is None and not args.secret_file:
            secret = _run_secret(args.address) or None
        if secret is None:
            print(f"morvarid shore: {reason}", file=sys.stderr)
            return 2

    def out(msg: dict) -> None:
        print(json.dumps(msg) if args.json else _format(msg), flush=True)

    code = 0
    try:
        with ShoreClient(host, port, timeout=args.timeout) as client:
            h = client.hello
            print(
                f"connected to {host}:{port} ({h.get('schema')}); "
                f"commands {'enabled' if h.get('commands_enabled') else 'DISABLED'}: {h.get('reason')}",
                flush=True,
            )
            if secret is not None:
                client.authenticate(secret)
                print("authenticated", flush=True)
            else:
                client.observe()
                print("observing read-only (telemetry, no commands)", flush=True)
                for m in client.backlog:
                    out(m)
                client.backlog.clear()
            todo = ([("mission", mission)] if mission else []) + commands
            for name, cargs in todo:
                ack = client.command(name, timeout=args.timeout, **cargs)
                for m in client.backlog:
                    if m.get("type") != "telemetry":
                        out(m)
                client.backlog.clear()
                out(ack)
                if not ack.get("ok"):
                    return 3
            if args.once:
                return 0
            seen = 0
            while args.count is None or seen < args.count:
                try:
                    msg = client.recv(timeout=max(5.0, args.timeout))
                except TimeoutError:
                    print("morvarid shore: no message for a while", file=sys.stderr)
                    return 1
                out(msg)
                if msg.get("type") == "telemetry":
                    seen += 1
    except KeyboardInterrupt:
        return 0
    except (OSError, ConnectionError, TimeoutError, P.ProtocolError) as exc:
        print(f"morvarid shore: {exc}", file=sys.stderr)
        code = 1
    return code


if __name__ == "__main__":
    sys.exit(main())
