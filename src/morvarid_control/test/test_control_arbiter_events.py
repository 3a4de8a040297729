"""mode_arbiter_node's event path (``publish_on_command``), in process on sim time.

With the clock held still no timer step can run, so a ``control/cmd_wrench`` that
comes out then was caused by the command that went in; with the clock stepped the
timer's part shows (mode switches, keep-alive, nothing sent twice).
"""

from __future__ import annotations

import rclpy
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from morvarid_common.testing import NodeTestContext
from morvarid_common.timeutil import fill_stamp
from morvarid_control.mode_arbiter_node import LATCHED, ModeArbiterNode
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String


class Helper:
    def __init__(self, ctx):
        n = rclpy.create_node("arbiter_events_helper", context=ctx.context)
        self.node = n
        self.clock_pub = n.create_publisher(Clock, "/clock", 10)
        self.pub = {
            "auto": n.create_publisher(WrenchStamped, "guidance/cmd_wrench", 10),
            "rc": n.create_publisher(WrenchStamped, "cmd/rc", 10),
        }
        self.thrust_pub = n.create_publisher(Vector3Stamped, "cmd/auto/thrust", 10)
        self.odom_pub = n.create_publisher(Odometry, "odometry/filtered", 10)
        self.cmds: list[float] = []  # force.x of control/cmd_wrench
        self.modes: list[str] = []
        n.create_subscription(
            WrenchStamped, "control/cmd_wrench", lambda m: self.cmds.append(m.wrench.force.x), 50
        )
        n.create_subscription(String, "control_mode", lambda m: self.modes.append(m.data), LATCHED)

    def clock(self, t: float) -> None:
        msg = Clock()
        fill_stamp(msg.clock, t)
        self.clock_pub.publish(msg)

    def command(self, source: str, force: float) -> None:
        w = WrenchStamped()
        w.wrench.force.x = force
        self.pub[source].publish(w)

    def odom(self) -> None:
        o = Odometry()
        o.header.frame_id = "map"
        o.pose.pose.orientation.w = 1.0
        o.pose.covariance[0] = o.pose.covariance[7] = 0.25
        o.pose.covariance[35] = 0.001
        self.odom_pub.publish(o)


def now(node) -> float:
    return round(node.get_clock().now().nanoseconds * 1e-9, 6)


def _setup(ctx, **params):
    overrides = [
        Parameter("use_sim_time", value=True),
        Parameter("gnss_action", value="continue"),
        Parameter("rate", value=20.0),
    ]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    arb = ModeArbiterNode(context=ctx.context, parameter_overrides=overrides)
    helper = Helper(ctx)
    ctx.add(arb, helper.node)
    assert ctx.spin_until(lambda: helper.pub["auto"].get_subscription_count() > 0, 5.0)
    return arb, helper


def _step_to(ctx, arb, helper, t: float) -> None:
    helper.clock(t)
    assert ctx.spin_until(lambda: now(arb) == t, 5.0)
    helper.odom()
    ctx.spin_for(0.05)


def _drive_auto(ctx, arb, helper) -> None:
    """Auto takes over at a timer step (100.05 s); the clock then stands at 100.05 s."""
    _step_to(ctx, arb, helper, 100.0)
    helper.command("auto", 10.0)
    ctx.spin_for(0.2)
    _step_to(ctx, arb, helper, 100.05)
    assert ctx.spin_until(lambda: arb.arbiter.mode == "auto", 5.0), arb.arbiter.mode
    assert ctx.spin_until(lambda: helper.cmds and helper.cmds[-1] == 10.0, 5.0)
    ctx.spin_for(0.2)


def test_arbiter_passes_the_driving_source_command_on_at_once():
    with NodeTestContext() as ctx:
        arb, helper = _setup(ctx)
        _drive_auto(ctx, arb, helper)
        n0 = len(helper.cmds)
        for k, f in enumerate((20.0, 30.0, 40.0)):
            helper.command("auto", f)
            assert ctx.spin_until(lambda k=k: len(helper.cmds) == n0 + k + 1, 5.0)
        # a thrust pair from the driving source counts too (eq 4: tau_u = T_p + T_s)
        tp = Vector3Stamped()
        tp.vector.x, tp.vector.y = 25.0, 25.0
        helper.thrust_pub.publish(tp)
        assert ctx.spin_until(lambda: len(helper.cmds) == n0 + 4, 5.0)
        assert helper.cmds[n0:] == [20.0, 30.0, 40.0, 50.0]
        assert now(arb) == 100.05  # the clock never moved: these were the commands' own
        assert arb.published_on_command == 4
        # rc is not driving yet: its command waits for the timer step ...
        helper.command("rc", 5.0)
        ctx.spin_for(0.3)
        assert len(helper.cmds) == n0 + 4 and arb.arbiter.mode == "auto"
        _step_to(ctx, arb, helper, 100.1)
        assert ctx.spin_until(lambda: helper.cmds[-1] == 5.0, 5.0)
        assert arb.arbiter.mode == "rc" and helper.modes[-1] == "rc"
        # ... and now auto's commands are not passed on, rc's are
        n1 = len(helper.cmds)
        helper.command("auto", 60.0)
        ctx.spin_for(0.3)
        assert len(helper.cmds) == n1
        helper.command("rc", 7.0)
        assert ctx.spin_until(lambda: len(helper.cmds) == n1 + 1, 5.0)
        assert helper.cmds[-1] == 7.0


def test_arbiter_without_publish_on_command_waits_for_its_timer():
    with NodeTestContext() as ctx:
        arb, helper = _setup(ctx, publish_on_command=False)
        _drive_auto(ctx, arb, helper)
        n0 = len(helper.cmds)
        helper.command("auto", 20.0)
        ctx.spin_for(0.4)
        assert len(helper.cmds) == n0 and arb.published_on_command == 0
        _step_to(ctx, arb, helper, 100.1)
        assert ctx.spin_until(lambda: helper.cmds[-1] == 20.0, 5.0)


def test_arbiter_timer_keeps_the_rate_but_does_not_repeat_a_fresh_command():
    with NodeTestContext() as ctx:
        arb, helper = _setup(ctx)
        _drive_auto(ctx, arb, helper)
        # commands at 40 Hz (every 25 ms of sim time), ticks at 20 Hz: nothing to add
        n0, q0 = len(helper.cmds), arb.ticks_quiet
        for k in range(1, 9):
            _step_to(ctx, arb, helper, round(100.05 + 0.025 * k, 6))
            helper.command("auto", 10.0)
            ctx.spin_for(0.03)
        ctx.spin_for(0.2)
        assert len(helper.cmds) - n0 == 8  # one per command
        assert arb.ticks_quiet - q0 >= 3
        # the guidance goes quiet (still live for auto_timeout 0.4 s): keep-alive ticks
        n1 = len(helper.cmds)
        for k in range(1, 5):
            _step_to(ctx, arb, helper, round(100.25 + 0.05 * k, 6))
        ctx.spin_for(0.2)
        assert len(helper.cmds) - n1 >= 3 and helper.cmds[-1] == 10.0
        # ... then auto is lost: the switch to stop goes out at once with zero
        for k in range(5, 11):
            _step_to(ctx, arb, helper, round(100.25 + 0.05 * k, 6))
        assert ctx.spin_until(lambda: arb.arbiter.mode == "stop", 5.0)
        assert ctx.spin_until(lambda: helper.cmds[-1] == 0.0, 5.0)
