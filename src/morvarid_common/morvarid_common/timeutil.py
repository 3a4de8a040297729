"""Time conversions between ROS messages and float seconds (no rclpy import)."""

from __future__ import annotations


def stamp_to_sec(stamp) -> float:
    """builtin_interfaces/Time (or Duration) -> float seconds."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def stamp_or_log_time(header, log_ns: int) -> float:
    """A recorded message's time (s): its header stamp, or the bag's log time when unset."""
    t = stamp_to_sec(header.stamp)
    return t if t > 0 else log_ns * 1e-9


def sec_to_stamp_fields(t: float) -> tuple[int, int]:
    """Float seconds -> (sec, nanosec) with 0 <= nanosec < 1e9, for any sign of t."""
    ns = int(round(t * 1e9))
    sec, nsec = divmod(ns, 1_000_000_000)
    return int(sec), int(nsec)


def fill_stamp(stamp, t: float):
    """Write float seconds t into a builtin_interfaces/Time and return it."""
    stamp.sec, stamp.nanosec = sec_to_stamp_fields(t)
    return stamp
