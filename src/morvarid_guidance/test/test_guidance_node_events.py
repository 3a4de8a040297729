"""The event-driven paths of guidance_node (``trigger``) and mixer_node
(``publish_on_command``), and guidance_node's tracked obstacles (``obstacles``), in
process on a private domain and on sim time.

Sim time is held still where a test must show that a message went out because another
came in (no timer can fire while the clock stands), and stepped where it checks what
the timers still do.
"""

from __future__ import annotations

import json

import pytest
import rclpy
from geometry_msgs.msg import TwistWithCovarianceStamped, WrenchStamped
from morvarid_common.obstacles import TRACK_FIELDS, Track, pack_tracks
from morvarid_common.testing import NodeTestContext
from morvarid_common.timeutil import fill_stamp, stamp_to_sec
from morvarid_guidance.guidance_node import GuidanceNode, GuidanceNodeConfig
from morvarid_guidance.mixer_node import MixerNode
from morvarid_guidance.planner import SCHEMA
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Float64, String

RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def plan_json() -> str:
    pts = [[float(i), 0.0] for i in range(41)]
    return json.dumps(
        {
            "schema": SCHEMA,
            "datum": {"lat": 36.856451, "lon": 53.369, "alt": 0.0},
            "speed": 1.0,
            "line_spacing": 5.0,
            "point_spacing": 1.0,
            "points": pts,
            "lines": [{"index": 0, "start": [0, 0], "end": [40, 0], "heading": 0.0}],
            "segments": [{"kind": "line", "line": 0, "first": 0, "last": 40}],
        }
    )


class Helper:
    def __init__(self, ctx):
        n = rclpy.create_node("events_helper", context=ctx.context)
        self.node = n
        self.clock_pub = n.create_publisher(Clock, "/clock", 10)
        self.odom_pub = n.create_publisher(Odometry, "odometry/filtered", RELIABLE)
        self.plan_pub = n.create_publisher(String, "mission/plan", LATCHED)
        self.wrench_pub = n.create_publisher(WrenchStamped, "guidance/cmd_wrench", RELIABLE)
        self.wrenches: list[tuple[float, float, float]] = []  # (stamp, force.x, torque.z)
        self.cte: list[float] = []
        self.port: list[float] = []
        n.create_subscription(WrenchStamped, "guidance/cmd_wrench", self._on_wrench, RELIABLE)
        n.create_subscription(
            Float64, "guidance/cross_track_error", lambda m: self.cte.append(m.data), RELIABLE
        )
        n.create_subscription(
            Float64, "thrusters/port/thrust", lambda m: self.port.append(m.data), RELIABLE
        )

    def _on_wrench(self, m: WrenchStamped) -> None:
        self.wrenches.append(
            (round(stamp_to_sec(m.header.stamp), 6), m.wrench.force.x, m.wrench.torque.z)
        )

    def clock(self, t: float) -> None:
        msg = Clock()
        fill_stamp(msg.clock, t)
        self.clock_pub.publish(msg)

    def odom(self, stamp: float, x: float, y: float, u: float = 1.0) -> None:
        m = Odometry()
        fill_stamp(m.header.stamp, stamp)
        m.header.frame_id = "map"
        m.pose.pose.position.x, m.pose.pose.position.y = x, y
        m.pose.pose.orientation.w = 1.0
        m.twist.twist.linear.x = u
        self.odom_pub.publish(m)

    def command(self, tau_u: float, tau_r: float = 0.0) -> None:
        w = WrenchStamped()
        w.wrench.force.x, w.wrench.torque.z = tau_u, tau_r
        self.wrench_pub.publish(w)


def node_time(node) -> float:
    return round(node.get_clock().now().nanoseconds * 1e-9, 6)


def _guidance(ctx, trigger: str) -> GuidanceNode:
    return GuidanceNode(
        context=ctx.context,
        parameter_overrides=[
            Parameter("use_sim_time", value=True),
            Parameter("trigger", value=trigger),
            Parameter("rate", value=10.0),
        ],
    )


def _start(ctx, node, helper, t: float = 100.0) -> None:
    ctx.add(node, helper.node)
    assert ctx.spin_until(lambda: helper.odom_pub.get_subscription_count() > 0, 5.0)
    helper.clock(t)
    assert ctx.spin_until(lambda: node_time(node) == t, 5.0)
    helper.plan_pub.publish(String(data=plan_json()))
    ctx.spin_for(0.3)  # the plan is pending until the first odometry; timer due at t fired


def test_guidance_computes_on_each_odometry_and_stamps_the_wrench_with_it():
    with NodeTestContext() as ctx:
        node = _guidance(ctx, "odometry")
        helper = Helper(ctx)
        _start(ctx, node, helper)
        n0 = len(helper.wrenches)
        # the clock stands at 100 s: no timer fires, so each wrench is one odometry's
        stamps = [99.95, 99.97, 99.99, 100.0]
        for k, s in enumerate(stamps):
            helper.odom(s, 2.0 + 0.1 * k, -1.0)
            assert ctx.spin_until(lambda k=k: len(helper.wrenches) >= n0 + k + 1, 5.0)
        ctx.spin_for(0.2)
        new = helper.wrenches[n0:]
        assert [w[0] for w in new] == stamps
        assert node.computed == len(stamps) and node.guidance.plan is not None
        assert all(w[2] > 0 for w in new)  # 1 m to starboard of the line: turn to port
        # cross-track error etc. at most about rate Hz: once, since node time stood still
        assert helper.cte == [pytest.approx(-1.0)]
        # 0.1 s later (one period) the next odometry brings the next one
        helper.clock(100.1)
        assert ctx.spin_until(lambda: node_time(node) == 100.1, 5.0)
        helper.odom(100.1, 2.5, -1.0)
        assert ctx.spin_until(lambda: len(helper.cte) == 2, 5.0)
        assert helper.wrenches[-1][0] == 100.1


def test_guidance_timer_trigger_waits_for_the_tick_and_uses_the_latest_odometry():
    with NodeTestContext() as ctx:
        node = _guidance(ctx, "timer")
        helper = Helper(ctx)
        _start(ctx, node, helper)
        n0 = len(helper.wrenches)
        helper.odom(99.98, 2.0, -1.0)
        helper.odom(99.99, 2.1, -1.0)
        ctx.spin_for(0.5)
        assert len(helper.wrenches) == n0 and node.computed == 0  # no tick, no command
        helper.clock(100.1)
        assert ctx.spin_until(lambda: len(helper.wrenches) > n0, 5.0)
        assert helper.wrenches[-1][0] == 99.99 and node.computed == 1


def test_guidance_on_odometry_still_sends_the_zero_wrench_when_odometry_stops():
    with NodeTestContext() as ctx:
        node = _guidance(ctx, "odometry")
        helper = Helper(ctx)
        _start(ctx, node, helper)
        helper.odom(99.99, 2.0, -1.0)
        assert ctx.spin_until(lambda: helper.wrenches[-1][0] == 99.99, 5.0)
        assert helper.wrenches[-1][1] != 0.0 and node.computed == 1
        # odometry stops; sim time goes on past odom_timeout (1 s): the timer zeroes it
        for k in range(1, 16):
            helper.clock(round(100.0 + 0.1 * k, 6))
            ctx.spin_for(0.03)
        assert ctx.spin_until(lambda: node.stale, 5.0)
        assert ctx.spin_until(lambda: helper.wrenches[-1][0] >= 101.1, 5.0)
        last = helper.wrenches[-1]
        assert last[1] == 0.0 and last[2] == 0.0 and node.computed == 1


def _current_msg(e: float, n: float, sigma: float) -> TwistWithCovarianceStamped:
    m = TwistWithCovarianceStamped()
    m.header.frame_id = "map"
    m.twist.twist.linear.x, m.twist.twist.linear.y = e, n
    cov = [0.0] * 36
    cov[0] = cov[7] = sigma * sigma
    m.twist.covariance = cov
    return m


def test_guidance_takes_the_ekf_water_current_and_forgets_a_bad_or_old_one():
    with NodeTestContext() as ctx:
        node = _guidance(ctx, "odometry")
        helper = Helper(ctx)
        pub = helper.node.create_publisher(
            TwistWithCovarianceStamped, "ekf/water_current", RELIABLE
        )
        _start(ctx, node, helper)
        assert ctx.spin_until(lambda: pub.get_subscription_count() > 0, 5.0)
        assert node.guidance.water_current is None
        pub.publish(_current_msg(0.01, 0.2, 0.01))
        assert ctx.spin_until(lambda: node.guidance.water_current is not None, 5.0)
        assert node.guidance.water_current == pytest.approx([0.01, 0.2])
        # not converged (sigma above current_max_sigma): not used
        pub.publish(_current_msg(0.3, 0.0, 0.2))
        assert ctx.spin_until(lambda: node.guidance.water_current is None, 5.0)
        # non-finite: counted and dropped, the good estimate kept
        pub.publish(_current_msg(0.01, 0.2, 0.01))
        assert ctx.spin_until(lambda: node.guidance.water_current is not None, 5.0)
        pub.publish(_current_msg(float("nan"), 0.2, 0.01))
        assert ctx.spin_until(lambda: node.bad_current == 1, 5.0)
        assert node.guidance.water_current == pytest.approx([0.01, 0.2])
        # no estimate for more than current_timeout (2 s of sim time): forgotten
        for k in range(1, 26):
            helper.clock(round(100.0 + 0.1 * k, 6))
            ctx.spin_for(0.02)
        assert ctx.spin_until(lambda: node.guidance.water_current is None, 5.0)


def test_guidance_node_refuses_an_unknown_trigger():
    with pytest.raises(ValueError):
        GuidanceNodeConfig(trigger="sometimes").validate()


def _mixer(ctx, **params) -> MixerNode:
    overrides = [Parameter("use_sim_time", value=True), Parameter("rate", value=20.0)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return MixerNode(context=ctx.context, parameter_overrides=overrides)


def _mixer_run(publish_on_command: bool, slew_rate: float = 0.0, steps: int = 16):
    """Commands at 40 Hz of sim time (25 ms steps) for ``steps`` steps; returns
    (mixer, thrust messages received right after the first command with the
    clock held, thrust messages received during the stepped part)."""
    with NodeTestContext() as ctx:
        mixer = _mixer(ctx, publish_on_command=publish_on_command, slew_rate=slew_rate)
        helper = Helper(ctx)
        ctx.add(mixer, helper.node)
        assert ctx.spin_until(lambda: helper.wrench_pub.get_subscription_count() > 0, 5.0)
        helper.clock(100.0)
        assert ctx.spin_until(lambda: node_time(mixer) == 100.0, 5.0)
        ctx.spin_for(0.3)
        n0 = len(helper.port)
        helper.command(100.0)
        ctx.spin_for(0.5)
        at_once = helper.port[n0:]
        n1 = len(helper.port)
        for k in range(1, steps + 1):
            helper.clock(round(100.0 + 0.025 * k, 6))
            ctx.spin_for(0.02)
            helper.command(100.0)
            ctx.spin_for(0.02)
        ctx.spin_for(0.3)
        return mixer, at_once, helper.port[n1:]


def test_mixer_publishes_at_once_on_a_command_and_its_timer_only_with_news():
    mixer, at_once, stepped = _mixer_run(publish_on_command=True)
    assert at_once == [pytest.approx(50.0)]  # the clock stood still: the command's own
    # 16 more commands, 8 timer ticks that had nothing new (a command came since the
    # previous tick, the same thrust): one message per command, none from the timer
    assert len(stepped) == 16 and all(v == pytest.approx(50.0) for v in stepped)
    assert mixer.ticks_quiet >= 7


def test_mixer_timer_publishes_a_changed_output_even_right_after_a_command():
    # a slew limit: the timer's output rises between commands, so each tick sends it
    mixer, at_once, stepped = _mixer_run(publish_on_command=True, slew_rate=100.0)
    assert len(stepped) >= 16 + 7
    assert stepped == sorted(stepped) and stepped[-1] <= 50.0 + 1e-9
    assert mixer.ticks_quiet <= 1


def test_mixer_without_publish_on_command_waits_for_its_tick():
    mixer, at_once, stepped = _mixer_run(publish_on_command=False)
    assert at_once == []
    assert 7 <= len(stepped) <= 9  # 20 Hz ticks over 0.4 s of sim time
    assert stepped[-1] == pytest.approx(50.0) and mixer.ticks_quiet == 0


def cloud(tracks, fields=TRACK_FIELDS) -> PointCloud2:
    m = PointCloud2(height=1, width=len(tracks), point_step=4 * len(fields), is_dense=True)
    m.row_step = m.point_step * m.width
    m.header.frame_id = "map"
    m.fields = [PointField(name=f, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                for i, f in enumerate(fields)]  # fmt: skip
    m.data = pack_tracks(tracks)
    return m


def test_guidance_node_avoids_a_tracked_buoy_and_drops_old_tracks():
    with NodeTestContext() as ctx:
        node = GuidanceNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("use_sim_time", value=True),
                Parameter("trigger", value="odometry"),
                Parameter("avoidance.safety_radius", value=3.0),
            ],
        )
        helper = Helper(ctx)
        pub = helper.node.create_publisher(PointCloud2, "obstacles", RELIABLE)
        _start(ctx, node, helper)
        helper.odom(100.0, 5.0, 0.0)
        assert ctx.spin_until(lambda: node.guidance.plan is not None and node.computed, 5.0)
        assert not node.guidance.decision.active
        # a buoy on the line 10 m ahead: the desired heading bends to starboard
        pub.publish(cloud([Track(15.0, 0.0, 0.5, id=4)]))
        assert ctx.spin_until(lambda: len(node.guidance.tracks) == 1, 5.0)
        c0 = node.computed
        helper.odom(100.0, 5.1, 0.0)
        assert ctx.spin_until(lambda: node.computed > c0, 5.0)
        ctx.spin_for(0.2)
        d = node.guidance.decision
        assert d.active and d.heading < 0.0 and d.encounter == "static"
        assert helper.wrenches[-1][2] < 0.0  # yaw moment to starboard
        assert node._status().values["avoiding"] is True
        # a cloud of another layout is refused and counted, the tracks kept
        pub.publish(cloud([Track(1.0, 1.0, 1.0)], fields=("x", "y", "z")))
        assert ctx.spin_until(lambda: node.bad_tracks == 1, 5.0)
        assert len(node.guidance.tracks) == 1
        # no cloud for longer than track_timeout: the tracks are dropped
        helper.clock(101.5)
        assert ctx.spin_until(lambda: node_time(node) == 101.5, 5.0)
        assert ctx.spin_until(lambda: node.guidance.tracks == [], 5.0)
