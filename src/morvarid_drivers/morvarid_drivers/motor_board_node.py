"""motor_board_node: thrust to the motor board's PWM; its RC, joystick and battery in.

Subscribes ``thrusters/{port,stbd}/thrust`` (std_msgs/Float64, N: the mixer, after the
mode arbiter) and ``board/request`` (std_msgs/String: arm | disarm | reset). Publishes
``cmd/manual`` and ``cmd/rc`` (WrenchStamped, the arbiter's manual and RC sources, only
while their switch is on), ``battery`` (BatteryState), ``board/pwm`` (Vector3Stamped:
the applied pulse widths, z = acknowledged seq), ``board/estop`` (std_msgs/Bool,
transient local) and ``diagnostics``. Logic: ``board.BoardLink``; protocol:
docs/motor_board.md; parameters: ``board.MotorBoardConfig``.
"""

from __future__ import annotations

import threading

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from morvarid_common.config import declare_config
from morvarid_common.diagnostics import DiagnosticsTimer
from morvarid_common.runner import run_node
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Bool, Float64, String

from . import board, ros_convert
from .serial_io import PortEvent, SerialReader

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class MotorBoardNode(Node):
    def __init__(self, node_name: str = "motor_board", **kwargs):
        super().__init__(node_name, **kwargs)
        self.cfg = cfg = declare_config(self, board.MotorBoardConfig)
        self.link = board.make_link(cfg)
        self._lock = threading.Lock()
        self.pubs = {
            s: self.create_publisher(WrenchStamped, f"cmd/{s}", 10) for s in ("manual", "rc")
        }
        self.pub_batt = self.create_publisher(BatteryState, "battery", qos_profile_sensor_data)
        self.pub_pwm = self.create_publisher(Vector3Stamped, "board/pwm", 10)
        self.pub_estop = self.create_publisher(Bool, "board/estop", LATCHED)
        for i, side in enumerate(("port", "stbd")):
            self.create_subscription(
                Float64,
                f"thrusters/{side}/thrust",
                lambda m, i=i: self._thrust(i, m.data),
                RELIABLE,
            )
        self.create_subscription(String, "board/request", self._request, 10)
        self.reader = SerialReader(
            cfg.port, cfg.baud, self.now, self._wakeup, cfg.read_timeout,
            cfg.reconnect_initial, cfg.reconnect_max, name=f"{self.get_name()}:board",
        )  # fmt: skip
        self.create_timer(1.0 / cfg.rate, lambda: self._send(*self.link.tick(self.now())))
        self.diag = DiagnosticsTimer(self, self._status, hardware_id=cfg.port)
        self.reader.start()

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _send(self, *frames) -> None:
        for f in frames:
            if f is not None:
                self.reader.write(f)

    def _thrust(self, side: int, value: float) -> None:
        with self._lock:
            self._send(self.link.thrust(side, value, self.now()))

    def _request(self, msg: String) -> None:
        with self._lock:
            ok, reason, frame = self.link.request(msg.data, self.now())
            self._send(frame)
        (self.get_logger().info if ok else self.get_logger().warning)(f"{msg.data!r}: {reason}")

    def _wakeup(self) -> None:  # in the reader thread: errors logged, reading goes on
        try:
            self._drain()
        except Exception as exc:
            if self.context.ok():
                self.get_logger().error(f"drain failed: {exc!r}")

    def _drain(self) -> None:
        with self._lock:
            for t, item in self.reader.drain():
                if isinstance(item, PortEvent):
                    self.get_logger().warning(f"board: {item.text}")
                    if item.kind == "opened" and item.opens > 1:
                        self.link.link_reset()
                elif t > 0.0:  # sim time before the first /clock: nothing to stamp with
                    for out in self.link.feed(item, t):
                        self._publish(out, t)

    def _publish(self, out, t: float) -> None:
        if isinstance(out, board.Wrench):
            self.pubs[out.source].publish(ros_convert.wrench(out, t))
        elif isinstance(out, board.BatteryReading):
            self.pub_batt.publish(
                ros_convert.battery_state(out.battery, t, self.cfg.battery_location)
            )
        elif isinstance(out, board.AppliedPwm):
            self.pub_pwm.publish(ros_convert.applied_pwm(out.ack, t))
        elif isinstance(out, board.EstopState):
            self.pub_estop.publish(Bool(data=out.active))
            self.get_logger().warning(f"board state {out.state}, e-stop {out.estop}")

    def _status(self):
        self._drain()
        ps = self.reader.state()
        return self.link.status(self.now(), ps.connected, ps.last_error, {"port_opens": ps.opens})

    def destroy_node(self):
        self.reader.close()
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(MotorBoardNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
