"""In-process test of ekf_node: simulated sensor messages in, odometry/filtered out.

A feeder node on the same private domain publishes ``clock`` (the EKF runs on sim time)
and, tick by tick, the simulated (``morvarid_ekf.synthetic``) GNSS fix as NavSatFix,
GNSS velocity, compass heading and IMU as sensor_msgs/Imu, and the thrust commands as
Float64; the test reads ``odometry/filtered`` and ``diagnostics`` and calls
``ekf/reset``.
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from morvarid_common.angles import quaternion_from_yaw, yaw_from_quaternion
from morvarid_common.testing import NodeTestContext
from morvarid_common.timeutil import fill_stamp, stamp_to_sec
from morvarid_ekf.conversions import enu_to_geodetic
from morvarid_ekf.ekf_node import EkfNode
from morvarid_ekf.estimator import GnssFix, GnssVelocity, Heading, ImuSample, ThrustCommand
from morvarid_ekf.synthetic import simulate_survey, survey_path
from morvarid_model.environment import EnvironmentParams
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from morvarid_ekf.config import EkfConfig

DATUM = (EkfConfig().datum_lat, EkfConfig().datum_lon, EkfConfig().datum_alt)


class Feeder(Node):
    def __init__(self, context):
        super().__init__("ekf_test_feeder", context=context)
        s = qos_profile_sensor_data
        self.clock = self.create_publisher(Clock, "/clock", 10)
        self.fix = self.create_publisher(NavSatFix, "gnss/fix", s)
        self.vel = self.create_publisher(TwistWithCovarianceStamped, "gnss/vel", s)
        self.heading = self.create_publisher(Imu, "compass/heading", s)
        self.imu = self.create_publisher(Imu, "imu/data", s)
        self.port = self.create_publisher(Float64, "thrusters/port/thrust", 10)
        self.stbd = self.create_publisher(Float64, "thrusters/stbd/thrust", 10)
        self.odom: list[Odometry] = []
        self.current: list[TwistWithCovarianceStamped] = []
        self.diag: list[DiagnosticArray] = []
        self.create_subscription(Odometry, "odometry/filtered", self.odom.append, 50)
        self.create_subscription(
            TwistWithCovarianceStamped, "ekf/water_current", self.current.append, 50
        )
        self.create_subscription(DiagnosticArray, "diagnostics", self.diag.append, 50)
        self.reset = self.create_client(Trigger, "ekf/reset")

    def tick(self, t: float) -> None:
        msg = Clock()
        fill_stamp(msg.clock, t)
        self.clock.publish(msg)

    def send(self, ev) -> None:
        if isinstance(ev, GnssFix):
            lat, lon, alt = enu_to_geodetic(ev.e, ev.n, DATUM)
            m = NavSatFix()
            fill_stamp(m.header.stamp, ev.t)
            m.header.frame_id = "gnss"
            m.status.status = NavSatStatus.STATUS_FIX
            m.latitude, m.longitude, m.altitude = lat, lon, alt
            var = float(ev.cov[0, 0])
            m.position_covariance = [var, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, 4 * var]
            m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
            self.fix.publish(m)
        elif isinstance(ev, GnssVelocity):
            m = TwistWithCovarianceStamped()
            fill_stamp(m.header.stamp, ev.t)
            m.header.frame_id = "map"
            m.twist.twist.linear.x, m.twist.twist.linear.y = ev.ve, ev.vn
            cov = [0.0] * 36
            cov[0], cov[7] = float(ev.cov[0, 0]), float(ev.cov[1, 1])
            m.twist.covariance = cov
            self.vel.publish(m)
        elif isinstance(ev, Heading):
            m = Imu()
            fill_stamp(m.header.stamp, ev.t)
            qx, qy, qz, qw = quaternion_from_yaw(ev.yaw)
            m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = qx, qy, qz, qw
            oc = [0.0] * 9
            oc[0] = oc[4] = 1e-3
            oc[8] = ev.var
            m.orientation_covariance = oc
            m.angular_velocity_covariance = [-1.0] + [0.0] * 8
            m.linear_acceleration_covariance = [-1.0] + [0.0] * 8
            self.heading.publish(m)
        elif isinstance(ev, ImuSample):
            m = Imu()
            fill_stamp(m.header.stamp, ev.t)
            m.angular_velocity.z = ev.yaw_rate
            m.linear_acceleration.x, m.linear_acceleration.y = ev.ax, ev.ay
            m.linear_acceleration.z = 9.81
            gc = [0.0] * 9
            gc[0] = gc[4] = gc[8] = ev.var_rate
            ac = [0.0] * 9
            ac[0] = ac[4] = ac[8] = ev.var_accel
            m.angular_velocity_covariance = gc
            m.linear_acceleration_covariance = ac
            self.imu.publish(m)
        elif isinstance(ev, ThrustCommand):
            self.port.publish(Float64(data=float(ev.port)))
            self.stbd.publish(Float64(data=float(ev.stbd)))


def _feed(ctx, feeder, run, t_end, spins=3):
    """Publish the clock and the run's events tick by tick (20 ms) up to t_end."""
    evs = [ev for ev in run.events if ev.t <= t_end + 1e-9]
    i = 0
    for k in range(int(round(t_end / 0.02)) + 1):
        t = k * 0.02
        feeder.tick(t)
        for _ in range(spins):
            ctx.executor.spin_once(timeout_sec=0.0)
        while i < len(evs) and evs[i].t <= t + 1e-9:
            feeder.send(evs[i])
            i += 1
        for _ in range(spins):
            ctx.executor.spin_once(timeout_sec=0.0)


def test_ekf_node_fuses_messages_and_publishes_odometry():
    path = survey_path(lines=1, length=60.0)
    run = simulate_survey(
        duration=25.0,
        env=EnvironmentParams(gust_force=10, gust_moment=5, wave_force=10, wave_moment=5),
        seed=3,
        path=path,
    )
    with NodeTestContext() as ctx:
        node = EkfNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("use_sim_time", value=True),
                Parameter("water_current", value=True),
                Parameter("diagnostics_period", value=0.5),
            ],
        )
        feeder = Feeder(ctx.context)
        ctx.add(node, feeder)
        ctx.spin_for(0.3)  # discovery
        _feed(ctx, feeder, run, 20.0)
        ctx.spin_until(lambda: len(feeder.odom) > 0 and len(feeder.diag) > 0, 3.0)

        est = node.est
        assert est.initialized
        # the fix, heading, velocity and IMU all reached the filter and were fused
        for name in ("gnss", "gnss_vel", "compass", "imu"):
            st = est.stats[name]
            assert st.updates > 0.8 * st.received > 0, name
        assert est.pd_repairs == 0

        # odometry: frames, rate (20 Hz of sim time), accuracy against the simulated truth
        assert len(feeder.odom) > 0.8 * 20.0 * (20.0 - 1.0)
        last = feeder.odom[-1]
        assert last.header.frame_id == "map"
        assert last.child_frame_id == "base_link"
        t = stamp_to_sec(last.header.stamp)
        assert 19.9 <= t <= 20.1
        truth = run.truth_at(round(t / 0.02) * 0.02)
        p = last.pose.pose
        assert math.hypot(p.position.x - truth[0], p.position.y - truth[1]) < 1.5
        q = p.orientation
        yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
        assert abs(math.remainder(yaw - truth[2], 2 * math.pi)) < math.radians(2.0)
        assert abs(last.twist.twist.linear.x - truth[3]) < 0.1
        pc = np.array(last.pose.covariance).reshape(6, 6)
        tc = np.array(last.twist.covariance).reshape(6, 6)
        for c in (pc, tc):
            assert np.allclose(c, c.T)
            assert np.all(np.linalg.eigvalsh(c) > 0)
        assert 0.01 < pc[0, 0] < 1.0 and 0.0 < pc[5, 5] < 1e-3
        assert feeder.current, "ekf/water_current not published with the option on"

        # diagnostics: a filter status and one per sensor, with innovation statistics
        names = {s.name for arr in feeder.diag for s in arr.status}
        for n in ("ekf: filter", "ekf: gnss", "ekf: compass", "ekf: imu", "ekf: gnss_vel"):
            assert n in names
        gnss = [s for arr in feeder.diag for s in arr.status if s.name == "ekf: gnss"][-1]
        kv = {v.key: v.value for v in gnss.values}
        assert int(kv["updates"]) > 0 and math.isfinite(float(kv["mean_nis"]))

        # reset service: back to waiting, then the next fix + heading start it again
        assert feeder.reset.wait_for_service(timeout_sec=2.0)
        fut = feeder.reset.call_async(Trigger.Request())
        assert ctx.spin_until(fut.done, 3.0)
        assert fut.result().success
        assert not est.initialized
        n_before = len(feeder.odom)
        feeder.tick(20.5)
        ctx.spin_for(0.2)
        assert len(feeder.odom) - n_before <= 1  # nothing more while uninitialised
        later = [ev for ev in run.events if 20.0 < ev.t <= 22.0]
        for k in range(101):
            t = 20.0 + 0.02 * k
            feeder.tick(t)
            ctx.executor.spin_once(timeout_sec=0.0)
            for ev in later:
                if abs(ev.t - t) < 1e-9:
                    feeder.send(ev)
            ctx.executor.spin_once(timeout_sec=0.0)
        ctx.spin_for(0.2)
        assert est.initialized and est.inits == 2 and est.resets == 1
