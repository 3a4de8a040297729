"""ekf_node's event path (``publish_on_gnss``): odometry right after each fix it takes.

In process on a private domain and on sim time: a feeder node publishes ``clock``, a
compass heading and GNSS fixes of a boat lying still at the map origin, heading East,
and reads ``odometry/filtered``. While the clock stands still no timer fires, so every
odometry message then is one a fix caused.
"""

from __future__ import annotations

from geometry_msgs.msg import TwistWithCovarianceStamped
from morvarid_common.angles import quaternion_from_yaw
from morvarid_common.testing import NodeTestContext
from morvarid_common.timeutil import fill_stamp, stamp_to_sec
from morvarid_ekf.conversions import enu_to_geodetic
from morvarid_ekf.ekf_node import EkfNode
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

from morvarid_ekf.config import EkfConfig

DATUM = (EkfConfig().datum_lat, EkfConfig().datum_lon, EkfConfig().datum_alt)
RATE = 20.0


class Feeder(Node):
    def __init__(self, context):
        super().__init__("ekf_events_feeder", context=context)
        s = qos_profile_sensor_data
        self.clock_pub = self.create_publisher(Clock, "/clock", 10)
        self.fix_pub = self.create_publisher(NavSatFix, "gnss/fix", s)
        self.vel_pub = self.create_publisher(TwistWithCovarianceStamped, "gnss/vel", s)
        self.heading_pub = self.create_publisher(Imu, "compass/heading", s)
        self.clock = 0.0
        self.odom: list[tuple[float, float]] = []  # (stamp, clock when received)
        self.create_subscription(Odometry, "odometry/filtered", self._on_odom, 100)

    def _on_odom(self, m: Odometry) -> None:
        self.odom.append((round(stamp_to_sec(m.header.stamp), 6), self.clock))

    def tick(self, t: float) -> None:
        self.clock = t
        msg = Clock()
        fill_stamp(msg.clock, t)
        self.clock_pub.publish(msg)

    def fix(self, t: float, e: float = 0.0, n: float = 0.0) -> None:
        lat, lon, alt = enu_to_geodetic(e, n, DATUM)
        m = NavSatFix()
        fill_stamp(m.header.stamp, t)
        m.header.frame_id = "gnss"
        m.status.status = NavSatStatus.STATUS_FIX
        m.latitude, m.longitude, m.altitude = lat, lon, alt
        var = 0.5
        m.position_covariance = [var, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, 4 * var]
        m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
        self.fix_pub.publish(m)
        v = TwistWithCovarianceStamped()
        fill_stamp(v.header.stamp, t)
        v.header.frame_id = "map"
        cov = [0.0] * 36
        cov[0] = cov[7] = 0.0025
        v.twist.covariance = cov
        self.vel_pub.publish(v)

    def heading(self, t: float, yaw: float = 0.0) -> None:
        m = Imu()
        fill_stamp(m.header.stamp, t)
        qx, qy, qz, qw = quaternion_from_yaw(yaw)
        m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = qx, qy, qz, qw
        m.orientation_covariance = [1e-3, 0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0, 1e-4]
        m.angular_velocity_covariance = [-1.0] + [0.0] * 8
        m.linear_acceleration_covariance = [-1.0] + [0.0] * 8
        self.heading_pub.publish(m)


def _node(ctx, **params) -> EkfNode:
    overrides = [Parameter("use_sim_time", value=True), Parameter("rate", value=RATE)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return EkfNode(context=ctx.context, parameter_overrides=overrides)


def _settle(ctx, spins: int = 4) -> None:
    for _ in range(spins):
        ctx.executor.spin_once(timeout_sec=0.0)


def _last_fix(node: EkfNode) -> float | None:
    t = node.est.stats["gnss"].last_stamp
    return None if t is None else round(t, 6)


def _frozen_clock_run(publish_on_gnss: bool):
    """Init at 100 s, then 5 fixes 0.2 s apart and an outlier, with the clock held at 100 s.

    Returns (node counters, odometry stamps, the fixes' stamps).
    """
    with NodeTestContext() as ctx:
        node = _node(ctx, publish_on_gnss=publish_on_gnss)
        feeder = Feeder(ctx.context)
        ctx.add(node, feeder)
        assert ctx.spin_until(lambda: feeder.fix_pub.get_subscription_count() > 0, 5.0)
        feeder.tick(100.0)
        assert ctx.spin_until(lambda: node._now() == 100.0, 5.0)
        ctx.spin_for(0.2)  # a timer that was due at the jump to 100 s has fired by now
        n0 = len(feeder.odom)
        stamps = [round(100.0 + 0.2 * k, 6) for k in range(6)]
        for t in stamps:
            feeder.heading(t)
            _settle(ctx)
            feeder.fix(t, 0.05, -0.05)
            assert ctx.spin_until(lambda t=t: _last_fix(node) == t, 5.0)
            _settle(ctx)
        # a fix 800 m away: gated out, the estimate is unchanged, nothing to publish
        rejected = node.est.stats["gnss"].rejections
        feeder.fix(101.3, 800.0, 0.0)
        assert ctx.spin_until(lambda: node.est.stats["gnss"].rejections == rejected + 1, 5.0)
        ctx.spin_for(0.3)
        assert node._now() == 100.0  # the clock never moved: no timer publication
        return node.published_on_gnss, [s for s, _ in feeder.odom[n0:]], stamps


def test_ekf_publishes_at_once_on_each_fix_it_takes_stamped_with_the_fix():
    count, odom, fixes = _frozen_clock_run(publish_on_gnss=True)
    # one message per fix taken (the first one initialised the filter), each stamped
    # with its fix (in order: the filter time is the fix time); none for the outlier
    assert count == len(fixes)
    assert odom == fixes


def test_ekf_without_publish_on_gnss_waits_for_its_timer():
    count, odom, _ = _frozen_clock_run(publish_on_gnss=False)
    assert count == 0 and odom == []


def test_ekf_timer_keeps_the_rate_and_skips_a_tick_just_after_a_fix():
    step = 0.005
    with NodeTestContext() as ctx:
        node = _node(ctx)
        feeder = Feeder(ctx.context)
        ctx.add(node, feeder)
        assert ctx.spin_until(lambda: feeder.fix_pub.get_subscription_count() > 0, 5.0)
        fixes: list[float] = []
        t0 = 100.0
        n_steps = 800  # 4 s of sim time
        for k in range(n_steps + 1):
            t = round(t0 + k * step, 6)
            feeder.tick(t)
            _settle(ctx, 3)
            if k % 20 == 0:  # 10 Hz compass
                feeder.heading(t)
            # fixes at 5 Hz with a phase that walks through the timer period
            if k % 40 == 0 or (k > 40 and k % 41 == 0 and k < 700):
                feeder.fix(t)
                fixes.append(t)
            _settle(ctx, 3)
        ctx.spin_for(0.3)
        assert node.est.initialized
        # the timer ran through the whole span: a publication or a skip at every tick
        ticks = node.published - node.published_on_gnss + node.timer_skipped
        assert abs(ticks - RATE * n_steps * step) <= 2
        fix_set = set(fixes)
        odom = [(s, c) for s, c in feeder.odom if s > t0 + 0.5]
        gnss_driven = [s for s, _ in odom if s in fix_set]
        timer = [s for s, _ in odom if s not in fix_set]
        # every fix after the start made a message of its own, at its stamp
        assert set(gnss_driven) == {f for f in fixes if f > t0 + 0.5}
        # no timer message less than half a period after a fix-driven one
        for s in timer:
            assert not any(0.0 <= s - g < 0.5 / RATE - 1e-6 for g in gnss_driven), s
        assert node.timer_skipped > 0
        # ... and the steady stream goes on: no gap longer than 1.5 periods (plus a step)
        stamps = sorted(s for s, _ in odom)
        gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
        assert max(gaps) <= 1.5 / RATE + step + 1e-6
