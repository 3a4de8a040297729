"""Read-only observers of the shore link (server.py, no ROS) and shore.json (shore_info)."""

from __future__ import annotations

import os
import stat
import time

import pytest
from morvarid_control.shore_client import ShoreClient
from morvarid_control.shore_info import connect_address, read_info, write_info

from morvarid_control import protocol as P

SECRET = b"observer-test-secret-0123456789"


def test_an_observer_gets_telemetry_and_the_path_is_not_timed_out_and_cannot_command(
    server_factory,
):
    srv = server_factory(auth_timeout=0.3)
    srv.set_path({"schema": P.SCHEMA, "type": "path", "path_id": 1, "lines": []})
    with ShoreClient("127.0.0.1", srv.port) as c:
        assert c.hello["observers"] is True
        ok = c.observe()
        assert ok["type"] == "observe_ok" and ok["max_observers"] == 4
        assert c.recv_until(lambda m: m["type"] == "path")[0] is not None
        time.sleep(1.0)  # > auth_timeout: an unauthenticated client would be gone
        for k in range(3):
            srv.broadcast_telemetry(P.telemetry_message(k, 0.1 * k, lat=36.8))
        tel = c.recv_until(lambda m: m["type"] == "telemetry")[0]
        assert tel is not None and tel["lat"] == 36.8
        srv.broadcast({"schema": P.SCHEMA, "type": "event", "event": "mission_status"})
        assert c.recv_until(lambda m: m["type"] == "event")[0] is not None
        # a command (even with a well-formed body) is refused and never reaches ROS
        c.send({"schema": P.SCHEMA, "type": "cmd", "body": '{"cmd":"abort","seq":1,"id":7}',
                "mac": "0" * 64})  # fmt: skip
        ack = c.recv_until(lambda m: m["type"] == "ack")[0]
        assert ack is not None and not ack["ok"] and ack["id"] == 7
        assert "read-only observer" in ack["reason"]
        assert srv.inbound.qsize() == 0
        st = srv.stats()
        assert st["observers"] == 1 and st["auth_timeouts"] == 0
        assert st["observer_commands"] == 1


def test_observers_are_limited_in_number_and_do_not_block_the_office(server_factory):
    srv = server_factory(max_observers=2, max_pending=2, max_clients=6)
    watchers = [ShoreClient("127.0.0.1", srv.port) for _ in range(2)]
    try:
        for w in watchers:
            w.observe()
        with ShoreClient("127.0.0.1", srv.port) as third:
            with pytest.raises(P.ProtocolError, match="observer limit reached"):
                third.observe()
        # the office still gets in and commands
        with ShoreClient("127.0.0.1", srv.port) as office:
            office.authenticate(SECRET)
            office.send(office.session.command("pause", id="p"))
            end = time.monotonic() + 5
            while srv.inbound.qsize() == 0 and time.monotonic() < end:
                time.sleep(0.01)
            assert srv.inbound.get_nowait()[2] == "pause"
        assert srv.stats()["observers_refused"] == 1
    finally:
        for w in watchers:
            w.close()


def test_observers_can_be_disabled(server_factory):
    srv = server_factory(max_observers=0)
    with ShoreClient("127.0.0.1", srv.port) as c:
        assert c.hello["observers"] is False
        with pytest.raises(P.ProtocolError, match="disabled"):
            c.observe()


def test_terminal_client_read_only_watches_without_the_secret(server_factory, capsys):
    import threading

    from morvarid_control import shore_client

    srv = server_factory(auth_timeout=0.2)
    stop = threading.Event()

    def feed():
        k = 0
        while not stop.is_set():
            k += 1
            srv.broadcast_telemetry(P.telemetry_message(k, k * 0.1, lat=36.8))
            time.sleep(0.05)

    th = threading.Thread(target=feed, daemon=True)
    th.start()
    try:
        code = shore_client.main([f"127.0.0.1:{srv.port}", "--read-only", "--count", "20"])
    finally:
        stop.set()
        th.join(5)
    out = capsys.readouterr().out
    assert code == 0, out
    assert "observing read-only" in out
    assert len([ln for ln in out.splitlines() if ln.startswith("#")]) == 20
    assert shore_client.main([f"127.0.0.1:{srv.port}", "--read-only", "--command", "pause"]) == 2


def test_shore_json_is_private_atomic_and_read_back(tmp_path):
    path = write_info(tmp_path / "shore.json", "0.0.0.0", 40123, b"ab" * 16, "generated")
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    info = read_info(tmp_path)  # the run directory works as well as the file
    assert info["port"] == 40123 and info["secret"] == "ab" * 16
    assert connect_address(info) == "127.0.0.1"
    write_info(path, "127.0.0.1", 40124, None, "secret_file '/etc/x'")
    assert "secret" not in read_info(path)
    assert [p.name for p in tmp_path.iterdir()] == ["shore.json"]  # no temporary left
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        read_info(tmp_path / "bad.json")
