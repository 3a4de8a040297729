"""shore_link_node in process: relaying, telemetry, and hostile clients (loopback only)."""

from __future__ import annotations

import json
import socket
import statistics
import time

import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from morvarid_common import contract
from morvarid_common.obstacles import Track, pack_tracks
from morvarid_common.testing import NodeTestContext
from morvarid_control.shore_client import MessageCollector, ShoreClient
from morvarid_control.shore_link_node import LATCHED, ShoreLinkNode, rss_bytes
from rclpy.parameter import Parameter
from sensor_msgs.msg import NavSatFix, PointCloud2, Range
from std_msgs.msg import String

from morvarid_control import protocol as P

SECRET = "shore-node-test-secret-0123456789"


def spinning(ctx):
    """Spin the executor in a thread while the test talks to the sockets."""
    return ctx.spinning()


class Graph:
    """Stand-ins for the rest of the graph: a fake arbiter and planner, sensor topics."""

    def __init__(self, ctx):
        n = rclpy.create_node("fake_graph", context=ctx.context)
        self.node = n
        self.requests: list[dict] = []
        self.missions: list[dict] = []
        self.gui: list[tuple[float, float]] = []
        self.pub_resp = n.create_publisher(String, "control/response", 10)
        self.pub_status = n.create_publisher(String, "mission/status", 10)
        self.pub_preview = n.create_publisher(String, "mission/preview", 10)
        self.pub_plan = n.create_publisher(String, "mission/plan", LATCHED)
        self.pub_mode = n.create_publisher(String, "control_mode", LATCHED)
        self.pub_fix = n.create_publisher(NavSatFix, "gnss/fix", 10)
        self.pub_depth = n.create_publisher(Range, "sonar/center/depth", 10)
        n.create_subscription(String, "control/request", self._on_request, 10)
        n.create_subscription(String, "mission/request", self._on_mission, 10)
        n.create_subscription(Vector3Stamped, "cmd/gui/thrust", self._on_gui, 10)
        n.create_timer(0.1, self._sensors)

    def _on_request(self, m):
        req = json.loads(m.data)
        self.requests.append(req)
        if "id" in req:  # answer as the mode arbiter would
            ok = req.get("request") != "set_mode" or req.get("mode") != "return"
            resp = {"id": req["id"], "request": req["request"], "ok": ok, "reason": "fake"}
            resp["mode"] = "hold"
            self.pub_resp.publish(String(data=json.dumps(resp)))

    def _on_mission(self, m):
        req = json.loads(m.data)
        self.missions.append(req)
        if "preview" in req:  # answer as the planner would: a plan, or a refusal
            wide = req["line_spacing"] > 100
            ans = {"preview": req["preview"], "accepted": not wide, "lines": 0 if wide else 1,
                   "reason": "too wide" if wide else "1 lines", "plan": None if wide else PLAN}  # fmt: skip
            self.pub_preview.publish(String(data=json.dumps(ans)))
            return
        self.pub_status.publish(
            String(data=json.dumps({"accepted": True, "reason": "planned", "lines": 3}))
        )

    def _on_gui(self, m):
        self.gui.append((m.vector.x, m.vector.y))

    def _sensors(self):
        f = NavSatFix()
        f.latitude, f.longitude = 36.856451, 53.369
        self.pub_fix.publish(f)
        r = Range()
        r.range = 7.25
        self.pub_depth.publish(r)


def _node(ctx, monkeypatch, secret=SECRET, **params):
    if secret is None:
        monkeypatch.delenv(P.ENV_SECRET, raising=False)
    else:
        monkeypatch.setenv(P.ENV_SECRET, secret)
    overrides = [Parameter("port", value=0)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return ShoreLinkNode(context=ctx.context, parameter_overrides=overrides)


PLAN = {
    "schema": "morvarid.plan/1",
    "datum": {"lat": 36.856451, "lon": 53.369, "alt": 0.0},
    "speed": 1.1,
    "line_spacing": 25.0,
    "point_spacing": 1.0,
    "points": [[float(e), 0.0] for e in range(151)],
    "lines": [{"index": 0, "start": [0.0, 0.0], "end": [150.0, 0.0], "direction": "W->E"}],
    "segments": [{"kind": "line", "line": 0, "first": 0, "last": 150}],
}


def test_authenticated_client_commands_are_relayed_and_acked(monkeypatch):
    with NodeTestContext() as ctx:
        node = _node(ctx, monkeypatch)
        g = Graph(ctx)
        ctx.add(node, g.node)
        with spinning(ctx), ShoreClient("127.0.0.1", node.port) as c:
            c.authenticate(SECRET.encode())
            col = MessageCollector(c)
            try:
                s = c.session
                c.send(s.command("gui_thrust", port=30.0, stbd=-10.0, id="g1"))
                assert col.wait(lambda m: m.get("id") == "g1")["ok"]
                end = time.monotonic() + 5
                while not g.gui and time.monotonic() < end:
                    time.sleep(0.01)
                assert g.gui[-1] == (30.0, -10.0)
                c.send(s.command("set_mode", mode="hold", id="s1"))
                ack = col.wait(lambda m: m.get("id") == "s1")
                assert ack["ok"] and ack["mode"] == "hold" and ack["reason"] == "fake"
                c.send(s.command("set_mode", mode="return", id="s2"))
                ack = col.wait(lambda m: m.get("id") == "s2")
                assert not ack["ok"]  # the arbiter's refusal is relayed
                corners = [
                    [36.8564, 53.369],
                    [36.8564, 53.3706],
                    [36.8569, 53.3706],
                    [36.8569, 53.369],
                ]
                c.send(
                    s.command(
                        "mission",
                        corners=corners,
                        line_spacing=25.0,
                        point_spacing=1.0,
                        speed=1.1,
                        id="m1",
                    )
                )
                ack = col.wait(lambda m: m.get("id") == "m1")
                assert ack["ok"] and ack["lines"] == 3 and ack["reason"] == "planned"
                assert g.missions[-1]["corners"] == corners
                assert g.missions[-1]["frame"] == "geodetic"
                assert col.wait(lambda m: m.get("event") == "mission_status")
                # telemetry with the paper's fields, and the path once planned
                g.pub_plan.publish(String(data=json.dumps(PLAN)))
                g.pub_mode.publish(String(data="auto"))
                path = col.wait(lambda m: m.get("type") == "path")
                assert path["n_points"] == 151 and len(path["lines"]) == 1
                tel = col.wait(
                    lambda m: (
                        m.get("type") == "telemetry"
                        and m["mode"] == "auto"
                        and m["lat"] is not None
                        and m["depth"]["center"] is not None
                    )
                )
                assert tel["lat"] == pytest.approx(36.856451)
                assert tel["depth"]["center"] == pytest.approx(7.25)
                assert tel["obstacles"] == [] and tel["path_id"] == 1
                assert tel["lon"] == pytest.approx(53.369)
                for key in ("heading", "speed", "water_temp", "battery_voltage", "cte", "line"):
                    assert tel[key] is None  # present, null until a source publishes it
                assert tel["depth"].keys() == {"port", "center", "stbd"}
                # obstacle_node's tracks (PointCloud2 in map) in the paper's "obstacles"
                pub_obs = g.node.create_publisher(PointCloud2, contract.OBSTACLES, 10)
                cloud = PointCloud2(height=1, width=1, point_step=32, row_step=32,
                                    data=pack_tracks([Track(10.0, 5.0, 1.5, id=4)]))  # fmt: skip
                tel = col.wait(
                    lambda m: (
                        pub_obs.publish(cloud)
                        or (m.get("type") == "telemetry" and bool(m["obstacles"]))
                    )
                )
                (o,) = tel["obstacles"]
                assert o["id"] == 4 and o["east"] == 10.0 and o["radius"] == 1.5
                assert o["lat"] == pytest.approx(36.856451 + 5.0 / 111_000, abs=2e-6)
                assert {r["request"] for r in g.requests} == {"set_mode"}
            finally:
                col.stop()
        assert node.server.stats()["commands"] == 4


def test_a_preview_is_answered_with_the_planners_plan_and_runs_nothing(monkeypatch):
    with NodeTestContext() as ctx:
        node = _node(ctx, monkeypatch)
        g = Graph(ctx)
        ctx.add(node, g.node)
        with ctx.spinning(), ShoreClient("127.0.0.1", node.port) as c:
            c.authenticate(SECRET.encode())
            col = MessageCollector(c)
            try:
                corners = [
                    [36.8564, 53.369],
                    [36.8564, 53.3706],
                    [36.8569, 53.3706],
                    [36.8569, 53.369],
                ]
                args = {"corners": corners, "point_spacing": 1.0, "speed": 1.1}
                c.send(c.session.command("preview", line_spacing=25.0, id="p1", **args))
                ack = col.wait(lambda m: m.get("id") == "p1")
                assert ack["ok"] and ack["cmd"] == "preview" and ack["lines"] == 1
                assert ack["path"]["type"] == "path" and len(ack["path"]["lines"]) == 1
                assert ack["path"]["lines"][0]["start"] == pytest.approx([36.856451, 53.369])
                c.send(c.session.command("preview", line_spacing=500.0, id="p2", **args))
                ack = col.wait(lambda m: m.get("id") == "p2")
                assert not ack["ok"] and ack["reason"] == "too wide" and "path" not in ack
                assert g.missions[0]["preview"] and g.missions[0]["corners"] == corners
                # neither the plan nor a mission event came: nothing was run
                assert not [m for m in col.msgs if m.get("type") in ("path", "event")]
            finally:
                col.stop()


def test_unauthenticated_client_cannot_command(monkeypatch):
    with NodeTestContext() as ctx:
        node = _node(ctx, monkeypatch)
        g = Graph(ctx)
        ctx.add(node, g.node)
        with spinning(ctx):
            with ShoreClient("127.0.0.1", node.port) as c:
                # an unauthenticated client: commands refused, no telemetry
                other = P.ClientSession(SECRET.encode())
                other.key = b"k" * 32  # a made-up session key
                c.send(other.command("start"))
                c.send(other.command("gui_thrust", port=100.0, stbd=100.0))
                acks = [c.recv(timeout=5.0) for _ in range(2)]
                assert all(a["type"] == "ack" and not a["ok"] for a in acks)
                assert all("not authenticated" in a["reason"] for a in acks)
                with pytest.raises(TimeoutError):
                    c.recv(timeout=0.5)  # no telemetry for an unauthenticated client
            with ShoreClient("127.0.0.1", node.port) as c:
                with pytest.raises(P.ProtocolError, match="authentication refused"):
                    c.authenticate(b"a wrong secret of some length")
            time.sleep(0.3)
        assert g.requests == [] and g.gui == [] and g.missions == []
        st = node.server.stats()
        assert st["unauthenticated"] == 2 and st["auth_failed"] == 1 and st["commands"] == 0


def test_without_a_secret_the_node_refuses_every_command_and_says_why(monkeypatch):
    with NodeTestContext() as ctx:
        node = _node(ctx, monkeypatch, secret=None, telemetry_without_auth=True)
        g = Graph(ctx)
        ctx.add(node, g.node)
        assert node.secret is None and P.ENV_SECRET in node.secret_reason
        with spinning(ctx), ShoreClient("127.0.0.1", node.port) as c:
            assert not c.hello["commands_enabled"]
            assert "every command is refused" in c.hello["reason"]
            with pytest.raises(P.ProtocolError, match="no shared secret"):
                c.authenticate(SECRET.encode())
            m = c.recv(timeout=5.0)
            while m["type"] != "telemetry":
                m = c.recv(timeout=5.0)
            assert m["type"] == "telemetry"  # read-only telemetry allowed by the parameter
        assert g.requests == []
        status = node._diagnostics()
        assert status.level == 1 and "commands disabled" in status.message


HOSTILE = [
    b"garbage\n",
    b"{\n",
    b"[1,2,3]\n",
    b'{"type": 1}\n',
    b'{"type": "bogus"}\n',
    b'{"type": "cmd", "body": "{}", "mac": "00"}\n',
    b"\xff\xfe\x00\n",
    b"[" * 6000 + b"]" * 6000 + b"\n",
    b"x" * 20000 + b"\n",
    b'{"type": "cmd", "schema": "morvarid.shore/1", "body": 5, "mac": null}\n',
]
COUNTED = ("malformed", "bad_type", "unauthenticated", "too_long", "rate_limited", "bad_schema")


def test_hostile_flood_and_200_clients_leave_the_node_serving_at_10hz(monkeypatch):
    with NodeTestContext() as ctx:
        node = _node(ctx, monkeypatch)
        g = Graph(ctx)
        ctx.add(node, g.node)
        with spinning(ctx), ShoreClient("127.0.0.1", node.port) as good:
            good.authenticate(SECRET.encode())
            col = MessageCollector(good)
            hostile: list[socket.socket] = []
            try:
                assert col.wait(lambda m: m.get("type") == "telemetry")
                rss0 = rss_bytes()
                st0 = node.server.stats()
                # 10,000 malformed or hostile lines over 5 connections
                for k in range(5):
                    s = socket.create_connection(("127.0.0.1", node.port))
                    s.settimeout(5.0)
                    hostile.append(s)
                    data = b"".join(HOSTILE[(k + i) % len(HOSTILE)] for i in range(2000))
                    s.sendall(data)

                def counted():
                    st = node.server.stats()
                    return sum(st[c] - st0[c] for c in COUNTED)

                end = time.monotonic() + 60
                while counted() < 10_000 and time.monotonic() < end:
                    time.sleep(0.05)
                assert counted() == 10_000  # every line answered or counted as rate-limited
                # errors were answered (one hostile client's replies)
                reply = hostile[0].recv(65536)
                assert b'"type":"error"' in reply or b'"type":"ack"' in reply
                # 200 connecting clients: half try a forged auth, half just sit there
                forged = {"schema": P.SCHEMA, "type": "auth", "cnonce": "ab" * 16, "mac": "0" * 64}
                for i in range(200):
                    s = socket.create_connection(("127.0.0.1", node.port))
                    if i % 2 == 0:
                        s.sendall(P.encode(forged))
                    hostile.append(s)
                assert node.server.alive
                # the authenticated client still commands and is still served
                good.send(good.session.command("ping", id="after"))
                assert col.wait(lambda m: m.get("id") == "after", 10.0)["ok"]
                n_before = len(col.telemetry())
                end = time.monotonic() + 20
                while len(col.telemetry()) < n_before + 15 and time.monotonic() < end:
                    time.sleep(0.05)
                st = node.server.stats()
                rss1 = rss_bytes()
            finally:
                col.stop()
                for s in hostile:
                    s.close()
        tel = col.telemetry()
        seqs = [m["seq"] for m in tel]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # not one message skipped
        gaps = [b["t"] - a["t"] for a, b in zip(tel, tel[1:], strict=False)]
        assert len(gaps) >= 15
        assert 0.08 <= statistics.median(gaps) <= 0.12  # 10 Hz by the node clock
        # every hostile connection (5 flooding + 200) failed auth, was evicted or still waits
        pending = st["clients"] - st["authenticated"]
        assert st["connections"] == 206 and st["auth_failed"] >= 1
        assert st["auth_failed"] + st["evicted"] + st["auth_timeouts"] + pending == 205
        assert st["clients"] <= node.cfg.max_clients
        assert st["clients"] - st["authenticated"] <= node.cfg.max_pending
        assert st["evicted"] > 0 and st["authenticated"] == 1
        assert st["buffered"] <= st["memory_bound"]
        assert rss1 - rss0 < 50e6  # bounded: buffers are capped, nothing accumulates
        assert g.requests == [] and g.gui == [] and g.missions == []
