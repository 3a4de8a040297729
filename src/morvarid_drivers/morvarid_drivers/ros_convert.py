"""Pure driver outputs -> ROS messages (message classes imported on first use).

No rclpy import: this module only needs the message packages, so it can be tested (and
used by a bag re-parser) without a node. Stamps are float seconds on the node clock
(the receive time of the chunk that completed the sentence).

REP-145: a quantity a message type carries but the device did not measure has
``covariance[0] = -1`` (compass: angular velocity without ROT and linear acceleration;
PASHR: angular velocity and linear acceleration).
"""

from __future__ import annotations

from morvarid_common import contract
from morvarid_common.timeutil import fill_stamp

from .compass import Heading
from .gnss import GnssFix, GnssTime, GnssVelocity, velocity_covariance
from .imu import ImuSample, quaternion_from_euler
from .sonar import Depth, WaterTemperature

_UNMEASURED = [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
_NAN = float("nan")


def _nan(v: float | None) -> float:
    return _NAN if v is None else float(v)


def navsatfix(fix: GnssFix, stamp: float, frame_id: str):
    from sensor_msgs.msg import NavSatFix

    msg = NavSatFix()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = frame_id
    msg.status.status = fix.status
    msg.status.service = fix.service
    msg.latitude = _nan(fix.latitude)
    msg.longitude = _nan(fix.longitude)
    msg.altitude = _nan(fix.altitude)
    msg.position_covariance = [float(c) for c in fix.covariance]
    msg.position_covariance_type = fix.covariance_type
    return msg


def twist(v: GnssVelocity, stamp: float, frame_id: str):
    """ENU velocity over ground (geometry_msgs/TwistWithCovarianceStamped)."""
    from geometry_msgs.msg import TwistWithCovarianceStamped

    msg = TwistWithCovarianceStamped()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = frame_id
    msg.twist.twist.linear.x = float(v.east)
    msg.twist.twist.linear.y = float(v.north)
    msg.twist.covariance = velocity_covariance(v)
    return msg


def time_reference(tr: GnssTime, stamp: float, source: str):
    from sensor_msgs.msg import TimeReference

    msg = TimeReference()
    fill_stamp(msg.header.stamp, stamp)
    fill_stamp(msg.time_ref, tr.utc)
    msg.source = source
    return msg


def heading_imu(h: Heading, stamp: float, frame_id: str):
    """Compass heading as sensor_msgs/Imu: yaw known, roll/pitch with huge variance."""
    from sensor_msgs.msg import Imu

    from .core import UNKNOWN_VARIANCE

    msg = Imu()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = frame_id
    x, y, z, w = quaternion_from_euler(0.0, 0.0, h.yaw)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
    oc = [0.0] * 9
    oc[0] = oc[4] = UNKNOWN_VARIANCE
    oc[8] = h.yaw_variance
    msg.orientation_covariance = oc
    if h.yaw_rate is not None:
        msg.angular_velocity.z = float(h.yaw_rate)
        ac = [0.0] * 9
        ac[0] = ac[4] = UNKNOWN_VARIANCE
        ac[8] = float(h.yaw_rate_variance)
        msg.angular_velocity_covariance = ac
    else:
        msg.angular_velocity_covariance = list(_UNMEASURED)
    msg.linear_acceleration_covariance = list(_UNMEASURED)
    return msg


def imu(sample: ImuSample, stamp: float, frame_id: str):
    from sensor_msgs.msg import Imu

    msg = Imu()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = frame_id
    if sample.orientation is not None:
        o = msg.orientation
        o.x, o.y, o.z, o.w = (float(c) for c in sample.orientation)
        msg.orientation_covariance = [float(c) for c in sample.orientation_covariance]
    else:
        msg.orientation_covariance = list(_UNMEASURED)
    if sample.angular_velocity is not None:
        a = msg.angular_velocity
        a.x, a.y, a.z = (float(c) for c in sample.angular_velocity)
        msg.angular_velocity_covariance = [float(c) for c in sample.angular_velocity_covariance]
    else:
        msg.angular_velocity_covariance = list(_UNMEASURED)
    if sample.linear_acceleration is not None:
        a = msg.linear_acceleration
        a.x, a.y, a.z = (float(c) for c in sample.linear_acceleration)
        msg.linear_acceleration_covariance = [
            float(c) for c in sample.linear_acceleration_covariance
        ]
    else:
        msg.linear_acceleration_covariance = list(_UNMEASURED)
    return msg


def range_msg(d: Depth, stamp: float, frame_id: str, fov: float, min_range, max_range):
    from sensor_msgs.msg import Range

    msg = Range()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = frame_id
    msg.radiation_type = Range.ULTRASOUND
    msg.field_of_view = float(fov)
    msg.min_range = float(min_range)
    msg.max_range = float(max_range)
    msg.range = float(d.depth)
    return msg


def temperature(t: WaterTemperature, stamp: float, frame_id: str):
    from sensor_msgs.msg import Temperature

    msg = Temperature()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = frame_id
    msg.temperature = float(t.celsius)
    msg.variance = float(t.variance)
    return msg


def messages(out, stamp: float, frame_id: str, cfg) -> list[tuple[str, object]]:
    """One driver output -> its ``[(relative topic, ROS message)]`` (none for others).

    The one mapping of the four drivers, used by their nodes and by the bag re-parser
    (``morvarid_bag.replay.Reparser``). ``cfg`` is the driver's config: GNSS
    ``time_ref_source``; sonar ``field_of_view``, ``min_range``, ``max_range``.
    """
    if isinstance(out, GnssFix):
        return [(contract.GNSS_FIX, navsatfix(out, stamp, frame_id))]
    if isinstance(out, GnssVelocity):
        return [(contract.GNSS_VEL, twist(out, stamp, frame_id))]
    if isinstance(out, GnssTime):
        return [(contract.GNSS_TIME_REFERENCE, time_reference(out, stamp, cfg.time_ref_source))]
    if isinstance(out, Heading):
        return [(contract.COMPASS_HEADING, heading_imu(out, stamp, frame_id))]
    if isinstance(out, ImuSample):
        return [(contract.IMU_DATA, imu(out, stamp, frame_id))]
    if isinstance(out, Depth):
        fov, lo, hi = cfg.field_of_view, cfg.min_range, cfg.max_range
        return [(contract.sonar_depth(out.name), range_msg(out, stamp, frame_id, fov, lo, hi))]
    if isinstance(out, WaterTemperature):
        return [(contract.SONAR_WATER_TEMPERATURE, temperature(out, stamp, frame_id))]
    return []


def raw(text: str):
    from std_msgs.msg import String

    return String(data=text)


# ---- motor board (board.py) ------------------------------------------------------------


def wrench(w, stamp: float):
    """A manual/RC stick command -> WrenchStamped (force.x = tau_u, torque.z = tau_r)."""
    from geometry_msgs.msg import WrenchStamped

    msg = WrenchStamped()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = contract.BASE_FRAME
    msg.wrench.force.x = float(w.tau_u)
    msg.wrench.torque.z = float(w.tau_r)
    return msg


def battery_state(b, stamp: float, location: str = "motor board"):
    """board_protocol.Battery -> BatteryState (current negative while discharging)."""
    from sensor_msgs.msg import BatteryState

    msg = BatteryState()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = contract.BASE_FRAME
    msg.voltage = _nan(b.voltage)
    msg.current = _NAN if b.current is None else -float(b.current)
    msg.charge = _nan(b.charge)
    msg.capacity = _NAN
    msg.design_capacity = _NAN
    msg.percentage = _NAN if b.soc is None else float(b.soc) / 100.0
    msg.temperature = _NAN
    msg.power_supply_status = (
        BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        if b.current is not None and b.current > 0
        else BatteryState.POWER_SUPPLY_STATUS_UNKNOWN
    )
    msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LION
    msg.present = True
    msg.location = location
    return msg


def applied_pwm(ack, stamp: float):
    """An acknowledgement -> Vector3Stamped (x port us, y stbd us, z the acked seq)."""
    from geometry_msgs.msg import Vector3Stamped

    msg = Vector3Stamped()
    fill_stamp(msg.header.stamp, stamp)
    msg.header.frame_id = contract.BASE_FRAME
    msg.vector.x, msg.vector.y, msg.vector.z = (
        float(ack.pwm_port),
        float(ack.pwm_stbd),
        float(ack.seq),
    )
    return msg
