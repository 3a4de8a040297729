"""Costs of morvarid_control: arbiter step, protocol work, shore-link telemetry with N clients.

- arbiter: ``Arbiter.step`` per call with auto driving and with hold (point control),
  and the share of one core it takes at its 20 Hz rate;
- protocol: encoding one telemetry message, verifying one signed command;
- shore link: the socket server (``server.ShoreServer``, the node's I/O thread, without
  ROS) broadcasting 10 Hz telemetry to N authenticated loopback clients; prints the
  delivered rate per client and the latency from broadcast to a client's read
  (p50/p99), against a raw loopback socket round trip measured in the same run.

    /work/main/.venv/bin/python bench/bench_control.py [--clients 1,8,16] [--seconds 3]
"""

from __future__ import annotations

import argparse
import math
import selectors
import socket
import statistics
import time

from morvarid_control.arbiter import Arbiter, ArbiterConfig
from morvarid_control.server import ServerLimits, ShoreServer
from morvarid_control.shore_client import ShoreClient

from morvarid_control import protocol as P

SECRET = b"bench-secret-0123456789abcdef"


def bench_arbiter(n: int = 20000) -> None:
    for mode in ("auto", "hold"):
        a = Arbiter(ArbiterConfig())
        t = 0.0
        if mode == "hold":
            a.odometry(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.05)
            a.request(0.0, {"request": "set_mode", "mode": "hold"})
        t0 = time.perf_counter()
        for k in range(n):
            t = k * 0.05
            if mode == "auto":
                a.command("auto", t, 100.0, 5.0)
            a.odometry(t, 3.0 + 0.001 * k, 1.0, 0.2, 0.1, 0.0, 0.01, 0.5, 0.05)
            a.gnss(t, True)
            out = a.step(t)
        dt = (time.perf_counter() - t0) / n
        assert out.mode == mode, out
        print(
            f"arbiter step ({mode}, with its inputs): {dt * 1e6:7.1f} us/call; "
            f"at 20 Hz {dt * 20 * 100:.3f} % of a core"
        )


def bench_protocol(n: int = 5000) -> None:
    msg = P.telemetry_message(
        1, 1.0, lat=36.8, lon=53.3, speed=1.1, depth_port=5, depth_center=5, depth_stbd=5
    )
    t0 = time.perf_counter()
    for _ in range(n):
        P.encode(msg)
    enc = (time.perf_counter() - t0) / n
    srv = P.ServerSession(SECRET)
    cli = P.ClientSession(SECRET)
    cli.accept(srv.authenticate(cli.auth_message({"nonce": srv.nonce})))
    cmds = [cli.command("gui_thrust", port=10.0, stbd=10.0) for _ in range(n)]
    t0 = time.perf_counter()
    for c in cmds:
        P.validate_command(srv.open_command(c))
    ver = (time.perf_counter() - t0) / n
    print(f"telemetry encode: {enc * 1e6:6.1f} us ({len(P.encode(msg))} bytes)")
    print(f"signed command verify + validate: {ver * 1e6:6.1f} us")


def raw_roundtrip(n: int = 2000) -> float:
    """Median send -> recv time of a 601-byte line over a TCP loopback connection."""
    ls = socket.create_server(("127.0.0.1", 0))
    a = socket.create_connection(ls.getsockname())
    b, _ = ls.accept()
    ls.close()
    a.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    lat = []
    for _ in range(n):
        t0 = time.perf_counter()
        a.sendall(b"x" * 600 + b"\n")
        got = 0
        while got < 601:
            got += len(b.recv(4096))
        lat.append(time.perf_counter() - t0)
    a.close()
    b.close()
    return statistics.median(lat)


def bench_shore(n_clients: int, seconds: float, rate: float = 10.0) -> dict:
    srv = ShoreServer(ServerLimits(max_clients=max(16, n_clients)), SECRET, "")
    srv.start("127.0.0.1", 0)
    clients = []
    try:
        for _ in range(n_clients):
            c = ShoreClient("127.0.0.1", srv.port)
            c.authenticate(SECRET)
            c.sock.setblocking(False)
            clients.append(c)
        sel = selectors.DefaultSelector()
        bufs = {}
        for c in clients:
            sel.register(c.sock, selectors.EVENT_READ, c)
            bufs[c] = bytearray(c._buf)
        sent: dict[int, float] = {}
        lat: list[float] = []
        got = dict.fromkeys(clients, 0)
        period = 1.0 / rate
        t_start = time.perf_counter()
        next_t = t_start
        seq = 0
        while True:
            now = time.perf_counter()
            if now >= t_start + seconds:
                break
            if now >= next_t:
                seq += 1
                sent[seq] = time.perf_counter()
                srv.broadcast_telemetry(P.telemetry_message(seq, now, lat=36.8, lon=53.3))
                next_t += period
            for key, _ in sel.select(timeout=max(0.0, min(next_t - time.perf_counter(), 0.01))):
                c = key.data
                try:
                    data = c.sock.recv(65536)
                except BlockingIOError:
                    continue
                t_rx = time.perf_counter()
                buf = bufs[c]
                buf += data
                while True:
                    nl = buf.find(b"\n")
                    if nl < 0:
                        break
                    m = P.decode(bytes(buf[:nl]))
                    del buf[: nl + 1]
                    if m.get("type") == "telemetry":
                        got[c] += 1
                        lat.append(t_rx - sent[m["seq"]])
        rates = [n / seconds for n in got.values()]
        lat.sort()
        return {
            "clients": n_clients,
            "sent_rate": seq / seconds,
            "min_rate": min(rates),
            "p50": lat[len(lat) // 2] if lat else math.nan,
            "p99": lat[min(len(lat) - 1, int(len(lat) * 0.99))] if lat else math.nan,
            "skipped": srv.stats()["telemetry_skipped"],
        }
    finally:
        for c in clients:
            c.close()
        srv.stop()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--clients", default="1,8,16")
    ap.add_argument("--seconds", type=float, default=3.0)
    args = ap.parse_args()
    bench_arbiter()
    bench_protocol()
    base = raw_roundtrip()
    print(f"baseline: raw TCP loopback 601-byte send->recv median {base * 1e6:.1f} us")
    for n in (int(x) for x in args.clients.split(",")):
        r = bench_shore(n, args.seconds)
        print(
            f"shore link (socket server, no ROS), {r['clients']:3d} clients: sent "
            f"{r['sent_rate']:.1f} Hz, slowest client got {r['min_rate']:.1f} Hz, latency "
            f"p50 {r['p50'] * 1e3:.2f} ms p99 {r['p99'] * 1e3:.2f} ms "
            f"(p50 = {r['p50'] / base:.1f}x the raw baseline), skipped {r['skipped']}"
        )


if __name__ == "__main__":
    main()
