"""motor_board_node in process against a pty whose other end this test plays (as the
board): thrust topics -> C frames, RC / joystick / battery frames -> topics, the board
silent -> ERROR on /diagnostics and no source published, the port gone and back ->
reconnected by itself."""

from __future__ import annotations

import os
import time
import tty

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from morvarid_common import board_protocol as bp
from morvarid_common.testing import NodeTestContext
from morvarid_drivers.motor_board_node import MotorBoardNode
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Float64


class BoardEnd:
    """A raw pty and a symlink to its slave: the test writes the board's frames."""

    def __init__(self, link):
        self.link = str(link)
        self.master = self.slave = -1
        self.buf = b""

    def open(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        tmp = self.link + ".tmp"
        os.symlink(os.ttyname(self.slave), tmp)
        os.replace(tmp, self.link)
        return self

    def close(self):
        if self.master >= 0:
            os.unlink(self.link)
            os.close(self.master)
            os.close(self.slave)
        self.master = self.slave = -1

    def send(self, *frames):
        os.write(self.master, b"".join(bp.encode(f) for f in frames))

    def commands(self) -> list:
        try:
            self.buf += os.read(self.master, 65536)
        except (BlockingIOError, OSError):
            pass
        *lines, self.buf = self.buf.split(b"\r\n")
        return [bp.decode(ln.decode(), bp.TO_BOARD) for ln in lines if ln]


@pytest.fixture
def ctx():
    with NodeTestContext() as c:
        yield c


def test_motor_board_node_end_to_end_on_a_pty(ctx, tmp_path):
    end = BoardEnd(tmp_path / "board").open()
    node = MotorBoardNode(
        context=ctx.context,
        parameter_overrides=[
            Parameter("port", value=str(tmp_path / "board")),
            Parameter("lost_timeout", value=0.5),
            Parameter("stale_timeout", value=0.2),
            Parameter("reconnect_initial", value=0.1),
            Parameter("reconnect_max", value=0.2),
        ],
    )
    probe = rclpy.create_node("probe", context=ctx.context)
    got = {"rc": [], "manual": [], "battery": [], "diag": []}
    probe.create_subscription(WrenchStamped, "cmd/rc", got["rc"].append, 10)
    probe.create_subscription(WrenchStamped, "cmd/manual", got["manual"].append, 10)
    probe.create_subscription(
        BatteryState, "battery", got["battery"].append, qos_profile_sensor_data
    )
    probe.create_subscription(DiagnosticArray, "diagnostics", got["diag"].append, 10)
    port = probe.create_publisher(Float64, "thrusters/port/thrust", 10)
    stbd = probe.create_publisher(Float64, "thrusters/stbd/thrust", 10)
    ctx.add(node, probe)

    def level():
        for arr in reversed(got["diag"]):
            for s in arr.status:
                if s.name == "motor_board: board":
                    return s.level[0], s.message
        return None, ""

    try:
        assert ctx.spin_until(lambda: node.reader.state().connected, 10)
        # the mixer's pair -> one C frame with the calibrated pulses
        sent = []
        c = node.link.curves[0]

        def frames_with(pulses):
            port.publish(Float64(data=60.0))
            stbd.publish(Float64(data=-20.0))
            sent.extend(end.commands())
            return any(
                isinstance(f, bp.Command) and (f.pwm_port, f.pwm_stbd) == pulses for f in sent
            )

        assert ctx.spin_until(lambda: frames_with((c.pwm(60.0), c.pwm(-20.0))), 10)
        # the board's frames -> topics; RC only with its switch up
        ch = (1500, 1500, 1800, 1500, 1900, 1500, 1500, 1500)

        def board_talks():
            end.send(
                bp.BoardStatus("D", "N", 500, 0),
                bp.Rc(False, ch),
                bp.Joystick(False, 0, 0),
                bp.Battery(51.5, 8.0, 120.0, 75.0),
            )
            return got["rc"] and got["battery"]

        assert ctx.spin_until(board_talks, 10)
        assert got["rc"][-1].wrench.force.x == pytest.approx(200.0 * 275 / 475)
        assert not got["manual"]
        b = got["battery"][-1]
        assert b.voltage == pytest.approx(51.5) and b.current == pytest.approx(-8.0)
        assert b.percentage == pytest.approx(0.75)

        # disarmed board: the node asks it to arm
        def armed_asked():
            sent.extend(end.commands())
            return any(isinstance(f, bp.ModeCommand) and f.command == "ARM" for f in sent)

        assert ctx.spin_until(armed_asked, 10)
        # the board falls silent: ERROR, and nothing more on cmd/rc
        ctx.spin_for(0.3)  # what was already written
        n_rc = len(got["rc"])
        t0 = time.monotonic()
        assert ctx.spin_until(lambda: level()[0] == 2, 10), level()
        assert "silent" in level()[1]
        assert len(got["rc"]) == n_rc
        assert time.monotonic() - t0 >= 0.4
        # unplugged (the pty and its symlink gone) and back: reconnects by itself
        end.close()
        assert ctx.spin_until(lambda: not node.reader.state().connected, 10)
        end = BoardEnd(tmp_path / "board").open()
        assert ctx.spin_until(lambda: node.reader.state().connected, 10)

        def ok_again():
            end.send(bp.BoardStatus("A", "N", 500, 0))
            return level()[0] == 0

        assert ctx.spin_until(ok_again, 10), level()
    finally:
        end.close()
