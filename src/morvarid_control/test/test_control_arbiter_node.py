"""mode_arbiter_node in process (private domain): RC over auto, guidance loss, gui link loss."""

from __future__ import annotations

import json

import rclpy
from geometry_msgs.msg import WrenchStamped
from morvarid_common.testing import NodeTestContext
from morvarid_control.mode_arbiter_node import LATCHED, ModeArbiterNode
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from std_msgs.msg import String


class Bench:
    """A helper node: publishes the sources at 20 Hz, records the arbiter's outputs."""

    def __init__(self, ctx):
        n = rclpy.create_node("bench", context=ctx.context)
        self.node = n
        self.pub = {
            "auto": n.create_publisher(WrenchStamped, "guidance/cmd_wrench", 10),
            "rc": n.create_publisher(WrenchStamped, "cmd/rc", 10),
            "gui": n.create_publisher(WrenchStamped, "cmd/gui", 10),
        }
        self.force = {"auto": 40.0, "rc": 20.0, "gui": 30.0}
        self.on = {"auto": False, "rc": False, "gui": False}
        self.pub_odom = n.create_publisher(Odometry, "odometry/filtered", 10)
        self.pub_req = n.create_publisher(String, "control/request", 10)
        self.odom_xy = (5.0, -3.0)
        self.cmds: list[tuple[float, float]] = []  # (node-clock t, force.x)
        self.modes: list[str] = []
        self.responses: list[dict] = []
        n.create_subscription(WrenchStamped, "control/cmd_wrench", self._on_cmd, 10)
        n.create_subscription(String, "control_mode", lambda m: self.modes.append(m.data), LATCHED)
        n.create_subscription(
            String, "control/response", lambda m: self.responses.append(json.loads(m.data)), 10
        )
        n.create_timer(0.05, self._tick)

    def _on_cmd(self, m: WrenchStamped) -> None:
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        self.cmds.append((t, m.wrench.force.x))

    def _tick(self) -> None:
        for src, on in self.on.items():
            if on:
                w = WrenchStamped()
                w.wrench.force.x = self.force[src]
                self.pub[src].publish(w)
        o = Odometry()
        o.header.frame_id = "map"
        o.pose.pose.position.x, o.pose.pose.position.y = self.odom_xy
        o.pose.pose.orientation.w = 1.0
        o.pose.covariance[0] = o.pose.covariance[7] = 0.25
        o.pose.covariance[35] = 0.001
        self.pub_odom.publish(o)

    def mode(self) -> str | None:
        return self.modes[-1] if self.modes else None


def _arbiter(ctx, **params):
    overrides = [Parameter("gnss_action", value="continue")]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return ModeArbiterNode(context=ctx.context, parameter_overrides=overrides)


def test_rc_overrides_auto_auto_resumes_and_guidance_loss_zeroes_thrust():
    with NodeTestContext() as ctx:
        arb = _arbiter(ctx, rc_timeout=0.5)
        bench = Bench(ctx)
        ctx.add(arb, bench.node)
        bench.on["auto"] = True
        assert ctx.spin_until(lambda: bench.mode() == "auto", 10.0), bench.modes
        assert ctx.spin_until(lambda: bench.cmds and bench.cmds[-1][1] == 40.0, 5.0)
        bench.on["rc"] = True
        assert ctx.spin_until(lambda: bench.mode() == "rc", 5.0), bench.modes
        assert ctx.spin_until(lambda: bench.cmds[-1][1] == 20.0, 5.0)
        bench.on["rc"] = False
        assert ctx.spin_until(lambda: bench.mode() == "auto", 5.0), bench.modes
        assert ctx.spin_until(lambda: bench.cmds[-1][1] == 40.0, 5.0)
        # the guidance process dies: zero thrust once its commands are auto_timeout old
        bench.on["auto"] = False
        assert ctx.spin_until(lambda: bench.mode() == "stop", 5.0), bench.modes
        last_auto = arb.arbiter.sources["auto"].last_t
        sw = arb.arbiter.switches[-1]
        assert sw.previous == "auto" and sw.mode == "stop"
        assert arb.arbiter.cfg.auto_timeout <= sw.t - last_auto < 0.5
        n = len(bench.cmds)
        ctx.spin_for(0.3)
        after = [f for t, f in bench.cmds[n:]]
        assert after and all(f == 0.0 for f in after)
        assert [s.mode for s in arb.arbiter.switches] == ["auto", "rc", "auto", "stop"]


def test_gui_link_loss_holds_where_the_boat_is_within_the_timeout():
    with NodeTestContext() as ctx:
        arb = _arbiter(ctx, gui_timeout=0.5, gui_loss_action="hold")
        bench = Bench(ctx)
        ctx.add(arb, bench.node)
        bench.on["gui"] = True
        assert ctx.spin_until(lambda: bench.mode() == "gui", 10.0), bench.modes
        bench.on["gui"] = False
        assert ctx.spin_until(lambda: bench.mode() == "hold", 5.0), bench.modes
        sw = arb.arbiter.switches[-1]
        assert "gui_lost" in sw.reason
        last_gui = arb.arbiter.sources["gui"].last_t
        assert 0.5 <= sw.t - last_gui < 0.5 + 0.5
        assert arb.arbiter.hold_point == (5.0, -3.0)
        assert "gui_lost" in arb.arbiter.status(sw.t)["failsafes"]


def test_requests_on_the_topic_are_answered_and_acted_on():
    with NodeTestContext() as ctx:
        arb = _arbiter(ctx)
        bench = Bench(ctx)
        ctx.add(arb, bench.node)
        bench.on["auto"] = True
        assert ctx.spin_until(lambda: bench.mode() == "auto", 10.0)
        bench.pub_req.publish(String(data=json.dumps({"id": "r1", "request": "pause"})))
        assert ctx.spin_until(lambda: any(r["id"] == "r1" for r in bench.responses), 5.0)
        r1 = next(r for r in bench.responses if r["id"] == "r1")
        assert r1["ok"] and r1["mode"] == "hold"
        assert ctx.spin_until(lambda: bench.mode() == "hold", 5.0)
        bench.pub_req.publish(String(data="{not json"))
        bench.pub_req.publish(
            String(data=json.dumps({"id": "r2", "request": "set_mode", "mode": "rc"}))
        )
        assert ctx.spin_until(lambda: any(r["id"] == "r2" for r in bench.responses), 5.0)
        r2 = next(r for r in bench.responses if r["id"] == "r2")
        assert not r2["ok"] and "transmitter" in r2["reason"]
        assert arb.bad_json == 1
        bench.pub_req.publish(String(data=json.dumps({"id": "r3", "request": "resume"})))
        assert ctx.spin_until(lambda: bench.mode() == "auto", 5.0), bench.modes
