"""Angle helpers, one home each: wrapping to [-pi, pi) and quaternion <-> yaw/roll/pitch.

Each function takes a float (and returns a float) or array-likes (and returns numpy
arrays, element-wise). Yaw follows REP-103 (ENU/FLU): 0 = East, counter-clockwise
positive.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def _is_scalar(*values) -> bool:
    return all(isinstance(v, (int, float)) for v in values)


def wrap_pi(a):
    """``a`` wrapped to [-pi, pi) (a float, or element-wise over an array-like)."""
    if not _is_scalar(a):
        a = np.asarray(a, dtype=float)
    return (a + math.pi) % TWO_PI - math.pi


def yaw_from_quaternion(x, y, z, w):
    """Yaw (rad, about z) of unit quaternions (x, y, z, w): floats or arrays."""
    if _is_scalar(x, y, z, w):
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    x, y, z, w = (np.asarray(v, dtype=float) for v in (x, y, z, w))
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def roll_pitch_from_quaternion(x, y, z, w):
    """(roll, pitch) in rad of unit quaternions (x, y, z, w), as numpy values."""
    x, y, z, w = (np.asarray(v, dtype=float) for v in (x, y, z, w))
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def msg_yaw(q) -> float:
    """Yaw of a ``geometry_msgs/Quaternion``-like object (``.x .y .z .w``)."""
    return yaw_from_quaternion(q.x, q.y, q.z, q.w)


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` about z."""
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)
