"""rclpy QoS profiles of the contract's QoS classes (``contract.QOS_CLASSES``), built once.

``profile(name)`` gives the profile of a contract topic, ``LATCHED``/``SENSOR``/``CLOCK``
the shared profiles of those classes; ``reliable(depth)`` a reliable, volatile profile.
"""

from __future__ import annotations

from functools import cache

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from . import contract

SENSOR = qos_profile_sensor_data
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
CLOCK = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


@cache
def reliable(depth: int = 10) -> QoSProfile:
    """Reliable, volatile, keep last ``depth`` (one shared profile per depth)."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def profile(name: str) -> QoSProfile:
    """The contract's QoS profile of a topic (relative or absolute name)."""
    t = contract.topic(name)
    if t.qos == contract.SENSOR:
        return SENSOR
    if t.qos == contract.LATCHED:
        return LATCHED
    if t.qos == contract.CLOCK:
        return CLOCK
    return reliable(t.depth)
