"""motor_board_node: thrust to the motor board's PWM; its RC, joystick and battery in.

Subscribes ``thrusters/{port,stbd}/thrust`` (std_msgs/Float64, N: the mixer, after the
mode arbiter) and ``board/request`` (std_msgs/String: arm | disarm | reset). Publishes
``cmd/manual`` and ``cmd/rc`` (WrenchStamped, the arbiter's manual and RC sources, only
while their switch is on), ``battery`` (BatteryState), ``board/pwm`` (Vector3Stamped:
the applied pulse widths, z = acknowledged seq), ``board/estop`` (std_msgs/Bool,
transient local) and ``diagnostics``. Logic: ``board.BoardLink`` on ``board.BoardPort``;
protocol: docs/motor_board.md; parameters: ``board.MotorBoardConfig``.
"""

from __future__ import annotations

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from morvarid_common import contract, qos
from morvarid_common.config import declare_config
from morvarid_common.diagnostics import DiagnosticsTimer
from morvarid_common.qos import LATCHED
from morvarid_common.runner import run_node
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Bool, Float64, String

from . import board
from . import ros_convert as rc

RELIABLE = qos.reliable(10)


class MotorBoardNode(Node):
    def __init__(self, node_name: str = "motor_board", **kwargs):
        super().__init__(node_name, **kwargs)
        self.cfg = cfg = declare_config(self, board.MotorBoardConfig)
        log = self.get_logger()
        self.port = board.BoardPort(cfg, self.now, self._publish, log.warning, f"{node_name}:board")
        self.link = self.port.link
        self.pubs = {
            s: self.create_publisher(WrenchStamped, contract.cmd(s), 10) for s in ("manual", "rc")
        }
        self.pub_batt = self.create_publisher(
            BatteryState, contract.BATTERY, qos_profile_sensor_data
        )
        self.pub_pwm = self.create_publisher(Vector3Stamped, contract.BOARD_PWM, 10)
        self.pub_estop = self.create_publisher(Bool, contract.BOARD_ESTOP, LATCHED)
        for i, topic in enumerate((contract.THRUSTER_PORT, contract.THRUSTER_STBD)):
            self.create_subscription(
                Float64,
                topic,
                lambda m, i=i: self.port.thrust(i, m.data),
                RELIABLE,
            )
        self.create_subscription(String, contract.BOARD_REQUEST, self._request, 10)
        self.create_timer(1.0 / cfg.rate, self.port.tick)
        self.diag = DiagnosticsTimer(self, self.port.status, hardware_id=cfg.port)
        self.reader = self.port.start().reader

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _request(self, msg: String) -> None:
        ok, reason = self.port.request(msg.data)
        (self.get_logger().info if ok else self.get_logger().warning)(f"{msg.data!r}: {reason}")

    def _publish(self, out, t: float) -> None:
        if isinstance(out, board.Wrench):
            self.pubs[out.source].publish(rc.wrench(out, t))
        elif isinstance(out, board.BatteryReading):
            self.pub_batt.publish(rc.battery_state(out.battery, t, self.cfg.battery_location))
        elif isinstance(out, board.AppliedPwm):
            self.pub_pwm.publish(rc.applied_pwm(out.ack, t))
        elif isinstance(out, board.EstopState):
            self.pub_estop.publish(Bool(data=out.active))
            self.get_logger().warning(f"board state {out.state}, e-stop {out.estop}")

    def destroy_node(self):
        self.port.close()
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(MotorBoardNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
