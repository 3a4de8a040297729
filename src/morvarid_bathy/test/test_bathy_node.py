"""bathy_node with the mode arbiter, in process on a leased domain, in sim time at 4x:
soundings and the grid come out, a shoal raises the alarm, ERROR on /diagnostics, and
the arbiter holds (its shallow-water failsafe). SIMULATED inputs."""

from __future__ import annotations

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from morvarid_bathy.bathy_node import BathyNode
from morvarid_common import contract, qos
from morvarid_common.testing import NodeTestContext
from morvarid_common.timeutil import fill_stamp
from morvarid_control.mode_arbiter_node import ModeArbiterNode
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import PointCloud2, Range
from std_msgs.msg import Bool, String

SPEEDUP = 4.0


class Feed:
    """Publishes /clock (4x wall), odometry (20 Hz), the auto wrench and the sounders
    (5 Hz of sim time); records what the nodes send back."""

    def __init__(self, ctx):
        n = rclpy.create_node("feed", context=ctx.context)
        self.node, self.t, self.k = n, 0.0, 0
        self.depth = 6.0  # below the surface, as the sonar driver publishes it
        self.pub_clock = n.create_publisher(Clock, contract.CLOCK_TOPIC, qos.CLOCK)
        self.pub_odom = n.create_publisher(Odometry, contract.ODOMETRY, qos.reliable(50))
        self.pub_auto = n.create_publisher(WrenchStamped, contract.GUIDANCE_CMD_WRENCH, 10)
        self.pub_sonar = {s: n.create_publisher(Range, contract.sonar_depth(s), qos.SENSOR)
                          for s in contract.SONAR_TRANSDUCERS}  # fmt: skip
        self.points, self.grids, self.alarms, self.modes, self.diag = [], [], [], [], []
        n.create_subscription(PointCloud2, contract.BATHY_SOUNDINGS,
                              lambda m: self.points.append(np.frombuffer(bytes(m.data), "<f4")),
                              qos.reliable(50))  # fmt: skip
        n.create_subscription(OccupancyGrid, contract.BATHY_GRID, self.grids.append, qos.LATCHED)
        n.create_subscription(Bool, contract.BATHY_SHALLOW_WATER,
                              lambda m: self.alarms.append(m.data), qos.LATCHED)  # fmt: skip
        n.create_subscription(String, contract.CONTROL_MODE,
                              lambda m: self.modes.append(m.data), qos.LATCHED)  # fmt: skip
        n.create_subscription(DiagnosticArray, contract.DIAGNOSTICS,
                              lambda m: self.diag.extend(m.status), 50)  # fmt: skip
        n.create_timer(0.0125, self._tick)  # 0.05 s of sim time

    def _tick(self) -> None:
        self.t += 0.05
        self.k += 1
        c = Clock()
        fill_stamp(c.clock, self.t)
        self.pub_clock.publish(c)
        o = Odometry()
        fill_stamp(o.header.stamp, self.t)
        o.header.frame_id = contract.MAP_FRAME
        o.pose.pose.position.x = 1.1 * self.t
        o.pose.pose.orientation.w = 1.0
        o.pose.covariance[0] = o.pose.covariance[7] = 0.09
        o.pose.covariance[35] = 1e-4
        o.twist.twist.linear.x = 1.1
        self.pub_odom.publish(o)
        w = WrenchStamped()
        w.wrench.force.x = 40.0
        self.pub_auto.publish(w)
        if self.k % 4 == 0:
            for p in self.pub_sonar.values():
                r = Range()
                fill_stamp(r.header.stamp, self.t - 0.01)
                r.range = self.depth
                p.publish(r)


def test_bathy_node_publishes_soundings_and_its_alarm_holds_the_boat():
    with NodeTestContext() as ctx:
        sim = Parameter("use_sim_time", value=True)
        bathy = BathyNode(context=ctx.context, parameter_overrides=[
            sim, Parameter("min_ukc", value=1.5), Parameter("grid_period", value=0.5)])  # fmt: skip
        arb = ModeArbiterNode(context=ctx.context, parameter_overrides=[
            sim, Parameter("gnss_action", value="continue"),
            Parameter("shallow_water_action", value="hold")])  # fmt: skip
        feed = Feed(ctx)
        ctx.add(bathy, arb, feed.node)
        assert ctx.spin_until(lambda: feed.modes and feed.modes[-1] == "auto", 30.0), feed.modes
        assert ctx.spin_until(lambda: len(feed.points) >= 30 and feed.grids, 30.0)
        pts = np.array(feed.points)
        clean = pts[:, 5] == 0
        assert clean.mean() > 0.9
        # depth 6 m below the surface (the driver's offset and the file's draft agree)
        assert np.allclose(-pts[clean, 2], 6.0, atol=1e-4)
        assert set(pts[:, 6].astype(int)) == {0, 1, 2}
        # the port sounder 0.6 m to the left of the track (North when heading East)
        assert np.allclose(pts[pts[:, 6] == 0, 1], 0.6, atol=1e-3)
        g = feed.grids[-1]
        assert g.info.resolution == 5.0 and max(g.data) >= 0
        assert feed.alarms and feed.alarms[-1] is False
        feed.depth = 1.5  # a shoal: UKC 1.15 m < 1.5 m
        assert ctx.spin_until(lambda: feed.alarms[-1] is True, 30.0)
        assert ctx.spin_until(lambda: feed.modes[-1] == "hold", 10.0), feed.modes
        assert ctx.spin_until(
            lambda: any(s.name.startswith("bathy") and s.level == b"\x02" and "SHALLOW" in s.message
                        for s in feed.diag), 10.0)  # fmt: skip
        assert "shallow_water" in arb.arbiter.active_failsafes()
