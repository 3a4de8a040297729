"""The shore link's socket server alone (no ROS): bounds, eviction, slow clients, limits."""

from __future__ import annotations

import socket
import threading
import time

import pytest
from morvarid_common.testing import wait_for
from morvarid_control.shore_client import ShoreClient

from morvarid_control import protocol as P

SECRET = b"server-test-secret-0123456789"


def test_authenticated_command_reaches_inbound_and_unauthenticated_does_not(server_factory):
    srv = server_factory()
    with ShoreClient("127.0.0.1", srv.port) as bad:
        bad.send(
            {"schema": P.SCHEMA, "type": "cmd", "body": '{"cmd":"start","seq":1}', "mac": "0" * 64}
        )
        ack, _ = bad.recv_until(lambda m: m["type"] == "ack")
        assert ack and not ack["ok"] and "not authenticated" in ack["reason"]
    with ShoreClient("127.0.0.1", srv.port) as good:
        good.authenticate(SECRET)
        good.send(good.session.command("set_mode", mode="hold", id="m1"))
        assert wait_for(lambda: srv.inbound.qsize() == 1)
    cid, cmd_id, name, args = srv.inbound.get_nowait()
    assert (cmd_id, name, args) == ("m1", "set_mode", {"mode": "hold"})
    assert srv.stats()["unauthenticated"] == 1 and srv.stats()["auth_ok"] == 1


def test_wrong_secret_closes_the_connection(server_factory):
    srv = server_factory()
    with ShoreClient("127.0.0.1", srv.port) as c:
        with pytest.raises(P.ProtocolError, match="authentication refused"):
            c.authenticate(b"not the right secret at all")
        with pytest.raises(ConnectionError):
            for _ in range(10):
                c.recv(timeout=2.0)
    assert srv.stats()["auth_failed"] == 1


def test_without_secret_every_command_is_refused_with_the_reason(server_factory):
    srv = server_factory(secret=None, telemetry_without_auth=True)
    with ShoreClient("127.0.0.1", srv.port) as c:
        assert c.hello["commands_enabled"] is False and "no secret" in c.hello["reason"]
        with pytest.raises(P.ProtocolError, match="no shared secret"):
            c.authenticate(SECRET)
        c.send({"schema": P.SCHEMA, "type": "cmd", "body": "{}", "mac": "0" * 64})
        ack, _ = c.recv_until(lambda m: m["type"] == "ack")
        assert ack and not ack["ok"] and "no secret" in ack["reason"]
        # read-only telemetry still flows
        srv.broadcast_telemetry(P.telemetry_message(1, 0.0))
        tel, _ = c.recv_until(lambda m: m["type"] == "telemetry")
        assert tel and tel["seq"] == 1
    assert srv.inbound.qsize() == 0


def test_overlong_lines_and_floods_are_answered_and_bounded(server_factory):
    srv = server_factory(max_line_bytes=1024, message_rate=5.0, message_burst=10.0)
    with ShoreClient("127.0.0.1", srv.port) as c:
        c.send_raw(b"x" * 5000 + b"\n" + b'{"type": "ping"}\n')
        err, seen = c.recv_until(lambda m: m["type"] == "error")
        assert err and "longer than 1024" in err["reason"]
        pong, _ = c.recv_until(lambda m: m["type"] == "pong")
        assert pong is not None  # the line after the long one is read normally
        c.send_raw(b"garbage\n" * 500)
        assert wait_for(lambda: srv.stats()["malformed"] + srv.stats()["rate_limited"] >= 500)
        st = srv.stats()
        assert st["rate_limited"] >= 480 and st["malformed"] <= 20 and st["too_long"] == 1
        err, _ = c.recv_until(lambda m: "rate limit" in m.get("reason", ""))
        assert err is not None


def test_slow_client_is_dropped_and_never_stalls_the_others(server_factory):
    srv = server_factory(max_output_bytes=200_000, telemetry_skip_bytes=50_000)
    slow = socket.socket()
    slow.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    slow.connect(("127.0.0.1", srv.port))
    slow_client_buf = slow.recv(4096)
    assert b"hello" in slow_client_buf
    sess = P.ClientSession(SECRET)
    hello = P.decode(slow_client_buf.split(b"\n")[0])
    slow.sendall(P.encode(sess.auth_message(hello)))
    with ShoreClient("127.0.0.1", srv.port) as fast:
        fast.authenticate(SECRET)
        assert wait_for(lambda: srv.stats()["authenticated"] == 2)
        big = {"schema": P.SCHEMA, "type": "event", "event": "x", "pad": "p" * 20_000}
        got = 0
        for k in range(100):  # 2 MB to each client: the slow one cannot take it
            srv.broadcast({**big, "k": k})
            srv.broadcast_telemetry(P.telemetry_message(k, k * 0.1))
            m, _ = fast.recv_until(lambda m, k=k: m["type"] == "telemetry" and m["seq"] == k)
            got += m is not None
        assert got == 100  # the reading client got every telemetry message
        assert wait_for(lambda: srv.stats()["slow_dropped"] == 1)
        st = srv.stats()
        assert st["authenticated"] == 1 and st["buffered"] <= st["memory_bound"]
        assert st["telemetry_skipped"] >= 1  # skipped for the slow one before the drop
    slow.close()


def test_pending_connections_are_bounded_by_evicting_the_oldest(server_factory):
    srv = server_factory(max_pending=4, max_clients=6)
    with ShoreClient("127.0.0.1", srv.port) as good:
        good.authenticate(SECRET)
        socks = []
        try:
            for _ in range(20):
                s = socket.create_connection(("127.0.0.1", srv.port))
                socks.append(s)
            assert wait_for(lambda: srv.stats()["connections"] == 21)
            st = srv.stats()
            assert st["clients"] <= 6 and st["clients"] - st["authenticated"] <= 4
            assert st["evicted"] == 16 and st["authenticated"] == 1
            # the authenticated client is still served
            srv.broadcast_telemetry(P.telemetry_message(5, 0.5))
            m, _ = good.recv_until(lambda m: m["type"] == "telemetry")
            assert m and m["seq"] == 5
        finally:
            for s in socks:
                s.close()


def test_max_clients_refuses_with_a_reason(server_factory):
    srv = server_factory(max_pending=2, max_clients=2)
    clients = [ShoreClient("127.0.0.1", srv.port) for _ in range(2)]
    try:
        for c in clients:
            c.authenticate(SECRET)
        s = socket.create_connection(("127.0.0.1", srv.port))
        s.settimeout(5.0)
        data = s.recv(4096)
        assert b"too many clients" in data
        s.close()
        assert wait_for(lambda: srv.stats()["refused"] == 1)
    finally:
        for c in clients:
            c.close()


def test_unauthenticated_connection_times_out(server_factory):
    srv = server_factory(auth_timeout=0.3)
    with ShoreClient("127.0.0.1", srv.port) as c:
        err, _ = c.recv_until(lambda m: m["type"] == "error", timeout=5.0)
        assert err and "not authenticated within" in err["reason"]
    assert wait_for(lambda: srv.stats()["auth_timeouts"] == 1)


def test_terminal_client_shows_telemetry_and_sends_commands(server_factory, monkeypatch, capsys):
    from morvarid_control import shore_client

    srv = server_factory()
    monkeypatch.setenv(P.ENV_SECRET, SECRET.decode())
    stop = False

    def feed():
        k = 0
        while not stop:
            k += 1
            srv.broadcast_telemetry(P.telemetry_message(k, k * 0.1, lat=36.8, depth_center=4.0))
            # the ROS side's job: answer queued commands
            while srv.inbound.qsize():
                cid, cmd_id, name, _ = srv.inbound.get_nowait()
                srv.send(cid, P.ack(cmd_id, name, True, "done", mode="hold"))
            time.sleep(0.05)

    th = threading.Thread(target=feed, daemon=True)
    th.start()
    try:
        code = shore_client.main(
            [f"127.0.0.1:{srv.port}", "--command", "set_mode=hold", "--count", "3"]
        )
    finally:
        stop = True
        th.join(5)
    out = capsys.readouterr().out
    assert code == 0
    assert "authenticated" in out and "ack set_mode [1] ok: done" in out
    assert len([ln for ln in out.splitlines() if ln.startswith("#")]) == 3
    assert "lat=36.8000000" in out and "depth=-/4.00/-" in out
    assert shore_client.main(["nohostport"]) == 2
    assert shore_client.main([f"127.0.0.1:{srv.port}", "--command", "fly"]) == 2
