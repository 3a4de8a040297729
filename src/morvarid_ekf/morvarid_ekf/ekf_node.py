"""``ekf_node``: thin ROS 2 adapter around ``estimator.Estimator`` (node name ``ekf``).

Subscribes (sensor-data QoS for sensors, reliable for the thrust commands):
``gnss/fix`` (NavSatFix, to ENU about the datum with pymap3d), ``gnss/vel``
(TwistWithCovarianceStamped, ENU), ``compass/heading`` (Imu, orientation only),
``imu/data`` (Imu, FLU), ``thrusters/port/thrust`` and ``thrusters/stbd/thrust``
(Float64, N; stamped with the node clock on receipt, Float64 has no header, but never
earlier than the filter time).

Design notes: ``docs/design/ekf.md``, section ``morvarid_ekf.ekf_node``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import TwistWithCovarianceStamped
from morvarid_common import contract, qos
from morvarid_common.angles import quaternion_from_yaw, yaw_from_quaternion
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.runner import run_node
from morvarid_common.timeutil import fill_stamp, stamp_to_sec
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from .config import EkfConfig
from .conversions import (
    current_covariance,
    geodetic_to_enu,
    pose_covariance,
    twist_covariance,
)
from .estimator import (
    ACCEPTED,
    INITIALIZED,
    REINIT,
    SENSORS,
    Estimator,
    GnssFix,
    GnssVelocity,
    Heading,
    ImuSample,
    ThrustCommand,
)
from .model import PSI, U, V, X, Y
from .model import R as YAW_RATE

# outcomes of a fix after which the estimate changed (published with publish_on_gnss)
_FIX_TAKEN = (ACCEPTED, REINIT, INITIALIZED)


@dataclass(frozen=True)
class EkfNodeConfig:
    """Parameters of the node alone (the filter's are ``config.EkfConfig``)."""

    publish_on_gnss: bool = param(
        True,
        "also publish odometry/filtered right after each GNSS fix the filter takes "
        "(stamped with the filter time); the rate timer keeps the steady stream",
    )

    odometry_trigger: str = param(
        "timer",
        "timer: odometry/filtered at rate Hz of the node clock, predicted to now; imu: on "
        "the IMU sample whose stamp crosses each 1/rate boundary, at that stamp (the same "
        "stream at any CPU load; the timer fills in when no IMU sample came for 2/rate)",
    )

    def validate(self) -> None:
        if self.odometry_trigger not in ("timer", "imu"):
            raise ValueError("odometry_trigger must be timer or imu")


class EkfNode(Node):
    """ROS adapter of the hull EKF (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__("ekf", **kwargs)
        self.cfg = declare_config(self, EkfConfig)
        self.node_cfg = declare_config(self, EkfNodeConfig)
        cfg = self.cfg
        self.est = Estimator(cfg)
        self._datum = (cfg.datum_lat, cfg.datum_lon, cfg.datum_alt)
        self.get_logger().info(f"map datum {cfg.datum_lat:.7f}, {cfg.datum_lon:.7f}")
        self._port = 0.0
        self._stbd = 0.0
        self.future_rejected = 0
        self.unstamped = 0
        self.no_fix = 0
        self.bad_thrust = 0
        self.published = 0
        self.published_on_gnss = 0
        self.timer_skipped = 0
        self._last_gnss_pub: float | None = None  # node-clock time of the last fix-driven one
        self._imu_slot: int | None = None  # the 1/rate slot of the last IMU-driven one
        self._last_imu_pub: float | None = None  # its node-clock time
        self.published_on_imu = 0
        sensor = qos_profile_sensor_data
        reliable = qos.reliable(10)
        self.create_subscription(NavSatFix, contract.GNSS_FIX, self._on_fix, sensor)
        self.create_subscription(
            TwistWithCovarianceStamped, contract.GNSS_VEL, self._on_vel, sensor
        )
        self.create_subscription(Imu, contract.COMPASS_HEADING, self._on_heading, sensor)
        self.create_subscription(Imu, contract.IMU_DATA, self._on_imu, sensor)
        self.create_subscription(Float64, contract.THRUSTER_PORT, self._on_port, reliable)
        self.create_subscription(Float64, contract.THRUSTER_STBD, self._on_stbd, reliable)
        self.odom_pub = self.create_publisher(Odometry, contract.ODOMETRY, reliable)
        self.current_pub = None
        if cfg.water_current:
            self.current_pub = self.create_publisher(
                TwistWithCovarianceStamped, contract.EKF_WATER_CURRENT, reliable
            )
        self.create_service(Trigger, contract.EKF_RESET, self._on_reset)
        self.create_timer(1.0 / cfg.rate, self._on_timer)
        self.diagnostics = DiagnosticsTimer(self, self._status, period=cfg.diagnostics_period)

    # ------------------------------------------------------------------ time
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _stamp(self, header) -> float | None:
        """Header stamp in s; None (refused, counted) if too far in the future."""
        now = self._now()
        t = stamp_to_sec(header.stamp)
        if t == 0.0:
            self.unstamped += 1
            return now
        if t > now + self.cfg.max_future_s:
            self.future_rejected += 1
            return None
        return t

    # ------------------------------------------------------------------ inputs
    def _on_fix(self, msg: NavSatFix) -> None:
        t = self._stamp(msg.header)
        if t is None:
            return
        if msg.status.status < NavSatStatus.STATUS_FIX:
            self.no_fix += 1
            return
        if not (math.isfinite(msg.latitude) and math.isfinite(msg.longitude)):
            self.est.process(GnssFix(t, math.nan, math.nan))  # counted as bad input
            return
        alt = msg.altitude if math.isfinite(msg.altitude) else self.cfg.datum_alt
        e, n = geodetic_to_enu(msg.latitude, msg.longitude, alt, self._datum)
        cov = None
        c = msg.position_covariance
        if (
            self.cfg.use_message_covariance
            and msg.position_covariance_type != NavSatFix.COVARIANCE_TYPE_UNKNOWN
            and c[0] > 0.0
            and c[4] > 0.0
        ):
            cov = np.array([[c[0], c[1]], [c[3], c[4]]])
        outcome = self.est.process(GnssFix(t, e, n, cov))
        if outcome == INITIALIZED:
            self.get_logger().info(f"started, heading from the {self.est.init_source}")
        if self.node_cfg.publish_on_gnss and outcome in _FIX_TAKEN:
            # the state just after the update (state_at does not predict backwards: at
            # the fix time in order, at the filter time after a re-filter)
            self._publish(t)
            self.published_on_gnss += 1
            self._last_gnss_pub = self._now()

    def _on_vel(self, msg: TwistWithCovarianceStamped) -> None:
        t = self._stamp(msg.header)
        if t is None:
            return
        lin = msg.twist.twist.linear
        c = msg.twist.covariance
        cov = None
        if self.cfg.use_message_covariance and c[0] > 0.0 and c[7] > 0.0:
            cov = np.array([[c[0], c[1]], [c[6], c[7]]])
        self.est.process(GnssVelocity(t, lin.x, lin.y, cov))

    def _on_heading(self, msg: Imu) -> None:
        t = self._stamp(msg.header)
        if t is None:
            return
        oc = msg.orientation_covariance
        if oc[0] == -1.0:
            self.est.process(Heading(t, math.nan))  # no orientation: bad input
            return
        q = msg.orientation
        yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
        var = oc[8] if self.cfg.use_message_covariance and oc[8] > 0.0 else None
        self.est.process(Heading(t, yaw, var))

    def _on_imu(self, msg: Imu) -> None:
        t = self._stamp(msg.header)
        if t is None:
            return
        gc = msg.angular_velocity_covariance
        ac = msg.linear_acceleration_covariance
        if gc[0] == -1.0:
            self.est.process(ImuSample(t, math.nan))  # no gyro: bad input
            return
        use_cov = self.cfg.use_message_covariance
        var_r = gc[8] if use_cov and gc[8] > 0.0 else None
        ax = ay = var_a = None
        if ac[0] != -1.0:
            ax = msg.linear_acceleration.x
            ay = msg.linear_acceleration.y
            if use_cov and ac[0] > 0.0 and ac[4] > 0.0:
                var_a = max(ac[0], ac[4])
        self.est.process(ImuSample(t, msg.angular_velocity.z, ax, ay, var_r, var_a))
        if self.node_cfg.odometry_trigger == "imu":
            slot = math.floor(t * self.cfg.rate + 1e-6)
            if slot != self._imu_slot and self.est.initialized and t >= self.est.t - 1e-9:
                self._imu_slot = slot
                self._publish(t)
                self.published_on_imu += 1
                self._last_imu_pub = self._now()

    def _thrust(self) -> None:
        # Float64 has no stamp: the command takes effect "now", but never before the
        # filter time (this node's clock can lag the drivers' stamps by a few ticks when
        # the executor is busy, and an input is not worth a history re-filter)
        t = self._now()
        if self.est.initialized and t < self.est.t:
            t = self.est.t
        self.est.process(ThrustCommand(t, self._port, self._stbd))

    def _on_port(self, msg: Float64) -> None:
        if not math.isfinite(msg.data):
            self.bad_thrust += 1
            return
        self._port = float(msg.data)
        self._thrust()

    def _on_stbd(self, msg: Float64) -> None:
        if not math.isfinite(msg.data):
            self.bad_thrust += 1
            return
        self._stbd = float(msg.data)
        self._thrust()

    def _on_reset(self, request, response):
        self.est.reset()
        response.success = True
        response.message = "EKF reset: waiting for a GNSS fix and a heading"
        self.get_logger().info(response.message)
        return response

    # ------------------------------------------------------------------ outputs
    def _on_timer(self) -> None:
        now = self._now()
        last = self._last_gnss_pub
        if last is not None and 0.0 <= now - last < 0.5 / self.cfg.rate:
            self.timer_skipped += 1  # a fix-driven message has just gone out
            return
        last = self._last_imu_pub
        if last is not None and 0.0 <= now - last < 2.0 / self.cfg.rate:
            self.timer_skipped += 1  # the IMU drives the stream
            return
        self._publish(now)

    def _publish(self, t_state: float) -> None:
        """Publish the estimate at ``t_state`` (predicted when later than the filter)."""
        est = self.est
        if not est.initialized:
            return
        x, P, t = est.state_at(t_state)
        msg = Odometry()
        fill_stamp(msg.header.stamp, t)
        msg.header.frame_id = self.cfg.map_frame
        msg.child_frame_id = self.cfg.base_frame
        pose = msg.pose.pose
        pose.position.x = float(x[X])
        pose.position.y = float(x[Y])
        qx, qy, qz, qw = quaternion_from_yaw(float(x[PSI]))
        pose.orientation.x, pose.orientation.y = qx, qy
        pose.orientation.z, pose.orientation.w = qz, qw
        msg.pose.covariance = pose_covariance(P)
        tw = msg.twist.twist
        tw.linear.x = float(x[U])
        tw.linear.y = float(x[V])
        tw.angular.z = float(x[YAW_RATE])
        msg.twist.covariance = twist_covariance(P)
        self.odom_pub.publish(msg)
        self.published += 1
        if self.current_pub is not None:
            c = est.layout.c
            cm = TwistWithCovarianceStamped()
            fill_stamp(cm.header.stamp, t)
            cm.header.frame_id = self.cfg.map_frame
            cm.twist.twist.linear.x = float(x[c])
            cm.twist.twist.linear.y = float(x[c + 1])
            cm.twist.covariance = current_covariance(P, c)
            self.current_pub.publish(cm)

    def _status(self) -> list[Status]:
        est = self.est
        now = self._now()
        stale = est.stale_sensors(now)
        ages = est.sensor_ages(now)
        values = {
            "initialized": est.initialized,
            "filter_time": f"{est.t:.3f}" if est.initialized else "none",
            "states": ",".join(est.layout.names),
            "pd_repairs": est.pd_repairs,
            "out_of_order_refiltered": est.out_of_order_refiltered,
            "out_of_order_rejected": est.out_of_order_rejected,
            "future_stamp_rejected": self.future_rejected,
            "unstamped": self.unstamped,
            "gnss_no_fix": self.no_fix,
            "bad_thrust": self.bad_thrust,
            "initialisations": est.inits,
            "resets": est.resets,
            "thrust_stale": est.thrust_stale(now),
            "published": self.published,
            "published_on_gnss": self.published_on_gnss,
            "published_on_imu": self.published_on_imu,
            "timer_skipped": self.timer_skipped,
        }
        if est.initialized:
            P = est.P
            values["position_std_m"] = f"{math.sqrt(P[X, X] + P[Y, Y]):.3f}"
            values["heading_std_deg"] = f"{math.degrees(math.sqrt(P[PSI, PSI])):.3f}"
            values["started_from"] = est.init_source
        if not est.initialized:
            level, message = (
                WARN,
                (
                    "waiting for a GNSS fix and a heading"
                    + (" (or a course over ground)" if self.cfg.init_heading_from_cog else "")
                ),
            )
        elif len(stale) == len(SENSORS):
            level, message = ERROR, "no sensor data: dead reckoning on the model alone"
        elif "gnss" in stale:
            level, message = WARN, f"no GNSS for {ages['gnss']:.1f} s: dead reckoning"
        elif stale:
            level, message = WARN, "stale: " + ", ".join(stale)
        else:
            level, message = OK, "ok"
        out = [Status(level, message, values, "filter")]
        for name in SENSORS:
            st = est.stats[name]
            sv = {
                "received": st.received,
                "updates": st.updates,
                "rejections": st.rejections,
                "reinits": st.reinits,
                "bad_input": st.bad_input,
                "last_nis": f"{st.last_nis:.3f}",
                "mean_nis": f"{st.mean_nis:.3f}",
                "nis_dof": st.dof,
                "age_s": f"{ages[name]:.3f}",
            }
            lvl = WARN if name in stale else OK
            out.append(Status(lvl, "stale" if name in stale else "ok", sv, name))
        return out


def main(args=None) -> int:
    return run_node(lambda: EkfNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
