"""``mixer_node`` (node name ``mixer``): wrench -> per-thruster thrust, with a watchdog.

Thin adapter around ``mixer.Mixer`` (parameters: ``mixer.MixerConfig`` plus
``cmd_topic``). Subscribes ``cmd_topic`` (default ``guidance/cmd_wrench``,
geometry_msgs/WrenchStamped: force.x = tau_u, torque.z = tau_r); with the mode arbiter
in the graph, point it at ``control/cmd_wrench``. Publishes ``thrusters/port/thrust``
and ``thrusters/stbd/thrust`` (std_msgs/Float64, N) on every command and at ``rate`` Hz,
and ``diagnostics``: ERROR while the watchdog holds the thrusters at zero (no command
for ``watchdog_timeout`` s). Time is the node clock (receive time), so sim time works:
the watchdog runs on simulated seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from geometry_msgs.msg import WrenchStamped
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.runner import run_node
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

from .mixer import Mixer, MixerConfig


@dataclass(frozen=True)
class MixerNodeConfig:
    cmd_topic: str = param("guidance/cmd_wrench", "wrench command topic")

    def validate(self) -> None:
        if not self.cmd_topic:
            raise ValueError("cmd_topic must not be empty")


_LEVELS = {"ok": OK, "warn": WARN, "error": ERROR}


class MixerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("mixer", **kwargs)
        self.cfg = declare_config(self, MixerConfig)
        self.node_cfg = declare_config(self, MixerNodeConfig)
        self.mixer = Mixer(self.cfg)
        self._was_tripped = False
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_port = self.create_publisher(Float64, "thrusters/port/thrust", reliable)
        self.pub_stbd = self.create_publisher(Float64, "thrusters/stbd/thrust", reliable)
        self.create_subscription(WrenchStamped, self.node_cfg.cmd_topic, self._on_cmd, reliable)
        self.create_timer(1.0 / self.cfg.rate, self._tick)
        self.diagnostics = DiagnosticsTimer(self, self._status)
        self.get_logger().info(
            f"mixer: {self.node_cfg.cmd_topic} -> thrusters, limits "
            f"[-{self.cfg.reverse_limit:g}, {self.cfg.max_thrust:g}] N, "
            f"watchdog {self.cfg.watchdog_timeout:g} s"
        )

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_cmd(self, msg: WrenchStamped) -> None:
        t = self._now()
        if not self.mixer.command(msg.wrench.force.x, msg.wrench.torque.z, t):
            self.get_logger().warning("non-finite wrench command refused", throttle_duration_sec=5)
            return
        self._publish(t)

    def _tick(self) -> None:
        self._publish(self._now())

    def _publish(self, t: float) -> None:
        tp, ts = self.mixer.update(t)
        if self.mixer.tripped and not self._was_tripped:
            self.get_logger().error(
                f"watchdog: no wrench command for {self.cfg.watchdog_timeout:g} s, thrust zero"
            )
        elif self._was_tripped and not self.mixer.tripped:
            self.get_logger().info("watchdog: fresh command, thrust resumed")
        self._was_tripped = self.mixer.tripped
        if not (math.isfinite(tp) and math.isfinite(ts)):  # cannot happen; never send NaN
            tp = ts = 0.0
        self.pub_port.publish(Float64(data=float(tp)))
        self.pub_stbd.publish(Float64(data=float(ts)))

    def _status(self) -> Status:
        level, message, values = self.mixer.status()
        return Status(_LEVELS[level], message, values)


def main(args=None) -> int:
    return run_node(lambda: MixerNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
