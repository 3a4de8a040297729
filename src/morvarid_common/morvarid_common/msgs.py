"""Field access of ROS messages that several nodes share (duck-typed, no rclpy import)."""

from __future__ import annotations

from .angles import msg_yaw


def odometry_state(msg) -> tuple[float, float, float, float, float, float]:
    """(x, y, yaw, u, v, r) of a nav_msgs/Odometry: map-frame pose, body-frame twist."""
    p = msg.pose.pose
    tw = msg.twist.twist
    return (
        p.position.x,
        p.position.y,
        msg_yaw(p.orientation),
        tw.linear.x,
        tw.linear.y,
        tw.angular.z,
    )
