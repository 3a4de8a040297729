"""Angle helpers, one home each: wrapping to [-pi, pi) and yaw <-> quaternion (ENU/FLU).

Plain arithmetic, so the same function takes a float or a numpy array (pass
``atan2=numpy.arctan2`` for arrays to ``yaw_from_quaternion``). Yaw follows REP-103:
0 = East, counter-clockwise positive.
"""

from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi


def wrap_pi(a):
    """``a`` wrapped to [-pi, pi) (a float, or a numpy array element-wise)."""
    return (a + math.pi) % TWO_PI - math.pi


def yaw_from_quaternion(x, y, z, w, atan2=math.atan2):
    """Yaw (rad, about z) of a unit quaternion (x, y, z, w); arrays with ``numpy.arctan2``."""
    return atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def msg_yaw(q) -> float:
    """Yaw of a ``geometry_msgs/Quaternion``-like object (``.x .y .z .w``)."""
    return yaw_from_quaternion(q.x, q.y, q.z, q.w)


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` about z."""
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)
