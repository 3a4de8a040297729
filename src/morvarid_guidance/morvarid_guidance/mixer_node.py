"""``mixer_node`` (node name ``mixer``): wrench -> per-thruster thrust, with a watchdog.

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.mixer_node``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from geometry_msgs.msg import WrenchStamped
from morvarid_common import contract, qos
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.runner import run_node
from rclpy.node import Node
from std_msgs.msg import Float64

from .mixer import Mixer, MixerConfig


@dataclass(frozen=True)
class MixerNodeConfig:
    cmd_topic: str = param(contract.GUIDANCE_CMD_WRENCH, "wrench command topic")
    publish_on_command: bool = param(
        True,
        "publish at once on each command, the timer only when the output changed or "
        "no command came since its previous tick (false: every timer tick only)",
    )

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
        self._last_out: tuple[float, float] | None = None
        self._cmd_since_tick = False
        self.published = 0
        self.ticks_quiet = 0  # timer ticks with nothing new to send
        reliable = qos.reliable(10)
        self.pub_port = self.create_publisher(Float64, contract.THRUSTER_PORT, reliable)
        self.pub_stbd = self.create_publisher(Float64, contract.THRUSTER_STBD, reliable)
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
        if self.node_cfg.publish_on_command:
            self._publish(t)
            self._cmd_since_tick = True

    def _tick(self) -> None:
        t = self._now()
        self._publish(t, tick=self.node_cfg.publish_on_command and self._cmd_since_tick)
        self._cmd_since_tick = False

    def _publish(self, t: float, tick: bool = False) -> None:
        """Update the mixer at ``t`` and publish (a quiet ``tick`` only a changed output)."""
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
        out = (float(tp), float(ts))
        if tick and out == self._last_out:
            self.ticks_quiet += 1
            return
        self._last_out = out
        self.published += 1
        self.pub_port.publish(Float64(data=out[0]))
        self.pub_stbd.publish(Float64(data=out[1]))

    def _status(self) -> Status:
        level, message, values = self.mixer.status()
        values["published"] = self.published
        values["ticks_quiet"] = self.ticks_quiet
        return Status(_LEVELS[level], message, values)


def main(args=None) -> int:
    return run_node(lambda: MixerNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
