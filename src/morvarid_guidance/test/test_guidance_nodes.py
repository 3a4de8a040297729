"""In-process node tests (private ROS domain): mixer watchdog on sim time, planner, guidance."""

from __future__ import annotations

import json
import math

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from morvarid_common.testing import NodeTestContext
from morvarid_guidance.guidance_node import GuidanceNode
from morvarid_guidance.mixer_node import MixerNode
from morvarid_guidance.planner import SCHEMA
from morvarid_guidance.planner_node import PlannerNode
from nav_msgs.msg import Odometry, Path
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, String

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


class SimClock:
    def __init__(self, node, t0: float = 100.0):
        self.pub = node.create_publisher(Clock, "/clock", 10)
        self.t = t0

    def set(self, t: float) -> None:
        self.t = t
        msg = Clock()
        msg.clock.sec = int(t)
        msg.clock.nanosec = int(round((t - int(t)) * 1e9))
        self.pub.publish(msg)


def node_time(node) -> float:
    return node.get_clock().now().nanoseconds * 1e-9


def diag_levels(diags: list, name: str) -> list[int]:
    return [s.level[0] for m in diags for s in m.status if s.name.startswith(name)]


def test_mixer_watchdog_runs_on_the_node_clock():
    with NodeTestContext() as ctx:
        mixer = MixerNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("use_sim_time", value=True),
                Parameter("slew_rate", value=0.0),
            ],
        )
        helper = rclpy.create_node("helper", context=ctx.context)
        clock = SimClock(helper)
        wrench = helper.create_publisher(WrenchStamped, "guidance/cmd_wrench", RELIABLE)
        port: list[float] = []
        diags: list = []
        helper.create_subscription(
            Float64, "thrusters/port/thrust", lambda m: port.append(m.data), RELIABLE
        )
        helper.create_subscription(DiagnosticArray, "diagnostics", diags.append, 10)
        ctx.add(mixer, helper)

        def at(t: float) -> None:
            clock.set(t)
            assert ctx.spin_until(lambda: abs(node_time(mixer) - t) < 1e-6, 5.0)

        at(100.0)
        assert ctx.spin_until(lambda: wrench.get_subscription_count() > 0, 5.0)
        cmd = WrenchStamped()
        cmd.wrench.force.x = 100.0
        wrench.publish(cmd)
        assert ctx.spin_until(lambda: port and port[-1] == pytest.approx(50.0), 5.0)
        # sim time stands still at 100.2 s: wall seconds pass but the watchdog does not
        at(100.2)
        ctx.spin_for(1.2)
        assert not mixer.mixer.tripped and port[-1] == pytest.approx(50.0)
        # 0.8 simulated seconds without a command: zero thrust and a diagnostics ERROR
        at(100.8)
        at(101.6)
        assert ctx.spin_until(lambda: port[-1] == 0.0, 5.0)
        assert mixer.mixer.tripped and mixer.mixer.trips == 1
        assert ctx.spin_until(lambda: 2 in diag_levels(diags, "mixer"), 5.0)
        # a fresh command resumes the thrust
        wrench.publish(cmd)
        assert ctx.spin_until(lambda: port[-1] == pytest.approx(50.0), 5.0)
        assert not mixer.mixer.tripped


def test_planner_node_publishes_plans_and_refuses_bad_missions():
    with NodeTestContext() as ctx:
        planner = PlannerNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("mission_file", value="caspian_field.yaml"),
                Parameter("boat_wait_s", value=0.0),  # no odometry here: plan at once
            ],
        )
        helper = rclpy.create_node("helper", context=ctx.context)
        plans: list = []
        paths: list = []
        status: list = []
        helper.create_subscription(String, "mission/plan", plans.append, LATCHED)
        helper.create_subscription(Path, "mission/path", paths.append, LATCHED)
        helper.create_subscription(String, "mission/status", status.append, LATCHED)
        req = helper.create_publisher(String, "mission/request", RELIABLE)
        ctx.add(planner, helper)
        # latched: the helper joined after the start-up plan was published
        assert ctx.spin_until(lambda: plans and paths and status, 5.0)
        plan = json.loads(plans[-1].data)
        assert plan["schema"] == SCHEMA and len(plan["lines"]) == 3
        assert len(paths[-1].poses) == len(plan["points"])
        assert paths[-1].header.frame_id == "map"
        assert json.loads(status[-1].data)["accepted"] is True
        assert ctx.spin_until(lambda: req.get_subscription_count() > 0, 5.0)
        bow_tie = {
            "frame": "enu",
            "corners": [[0, 0], [50, 50], [50, 0], [0, 50]],
            "line_spacing": 5,
        }
        req.publish(String(data=json.dumps(bow_tie)))
        assert ctx.spin_until(lambda: len(status) >= 2, 5.0)
        st = json.loads(status[-1].data)
        assert st["accepted"] is False and "self-intersecting" in st["reason"]
        ctx.spin_for(0.2)
        assert len(plans) == 1 and planner.plan is not None  # the current plan is kept
        good = "frame: enu\ncorners: [[0, 0], [60, 0], [60, 20], [0, 20]]\nline_spacing: 10\n"
        req.publish(String(data=good))
        assert ctx.spin_until(lambda: len(plans) >= 2 and len(status) >= 3, 5.0)
        assert len(json.loads(plans[-1].data)["lines"]) == 3
        assert json.loads(status[-1].data) == {
            "accepted": True,
            "reason": "mission/request: mission planned",
            "lines": 3,
        }
        # previews: planned and answered on mission/preview, never run nor announced
        previews: list = []
        helper.create_subscription(String, "mission/preview", previews.append, RELIABLE)
        ctx.spin_for(0.2)
        n_plans, n_status = len(plans), len(status)
        wide = {"frame": "enu", "corners": [[0, 0], [80, 0], [80, 30], [0, 30]], "line_spacing": 10}
        req.publish(String(data=json.dumps({**wide, "preview": "p1"})))
        req.publish(String(data=json.dumps({**wide, "line_spacing": 40, "preview": "p2"})))
        assert ctx.spin_until(lambda: len(previews) >= 2, 5.0)
        p1, p2 = (json.loads(m.data) for m in previews[:2])
        assert p1["preview"] == "p1" and p1["accepted"] and p1["lines"] == 4
        assert p1["plan"]["schema"] == SCHEMA and len(p1["plan"]["lines"]) == 4
        assert p2["preview"] == "p2" and not p2["accepted"] and p2["plan"] is None
        assert "wider than the area" in p2["reason"]
        ctx.spin_for(0.2)
        assert (len(plans), len(status)) == (n_plans, n_status)  # the running plan is kept
        assert len(planner.plan.lines) == 3


def short_plan() -> str:
    pts = [[float(i), 0.0] for i in range(11)]
    return json.dumps(
        {
            "schema": SCHEMA,
            "datum": {"lat": 36.856451, "lon": 53.369, "alt": 0.0},
            "speed": 1.0,
            "line_spacing": 5.0,
            "point_spacing": 1.0,
            "points": pts,
            "lines": [{"index": 0, "start": [0, 0], "end": [10, 0], "heading": 0.0}],
            "segments": [{"kind": "line", "line": 0, "first": 0, "last": 10}],
        }
    )


def test_guidance_node_outputs_and_exits_when_complete():
    with NodeTestContext() as ctx:
        node = GuidanceNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("use_sim_time", value=True),
                Parameter("exit_when_complete", value=True),
                Parameter("complete_hold_s", value=2.0),
            ],
        )
        helper = rclpy.create_node("helper", context=ctx.context)
        clock = SimClock(helper)
        plan_pub = helper.create_publisher(String, "mission/plan", LATCHED)
        odom_pub = helper.create_publisher(Odometry, "odometry/filtered", RELIABLE)
        wrenches: list = []
        progress: list = []
        cte: list = []
        helper.create_subscription(WrenchStamped, "guidance/cmd_wrench", wrenches.append, 10)
        helper.create_subscription(String, "guidance/progress", progress.append, 10)
        helper.create_subscription(Float64, "guidance/cross_track_error", cte.append, 10)
        ctx.add(node, helper)
        clock.set(100.0)
        # no plan yet: zero wrench (idle)
        assert ctx.spin_until(lambda: wrenches, 5.0)
        assert wrenches[-1].wrench.force.x == 0.0 and not node.done()

        def odom(x, y, u):
            m = Odometry()
            m.pose.pose.position.x, m.pose.pose.position.y = x, y
            m.pose.pose.orientation.w = 1.0
            m.twist.twist.linear.x = u
            odom_pub.publish(m)

        plan_pub.publish(String(data="{not json"))
        assert ctx.spin_until(lambda: node.bad_plans == 1, 5.0)
        odom(3.0, -1.0, 1.0)
        plan_pub.publish(String(data=short_plan()))
        assert ctx.spin_until(lambda: node.guidance.plan is not None, 5.0)
        t = 100.0
        for _ in range(5):
            t += 0.1
            odom(3.0, -1.0, 1.0)
            clock.set(t)
            ctx.spin_for(0.05)
        assert ctx.spin_until(lambda: progress and cte, 5.0)
        p = json.loads(progress[-1].data)
        assert p["state"] == "running" and p["line"] == 1 and p["lines"] == 1
        assert abs(p["t"] - t) < 0.5  # the node's (sim) time
        assert cte[-1].data == pytest.approx(-1.0)  # 1 m to starboard
        assert wrenches[-1].wrench.torque.z > 0  # so turn to port
        # at the end, stopped: complete, then done after complete_hold_s of sim time
        for _ in range(60):
            t += 0.1
            odom(9.8, 0.0, 0.0)
            clock.set(t)
            ctx.spin_for(0.02)
            if node.done():
                break
        assert node.done() and node.exit_code == 0
        assert json.loads(progress[-1].data)["state"] == "complete"
        assert math.isfinite(wrenches[-1].wrench.force.x)
