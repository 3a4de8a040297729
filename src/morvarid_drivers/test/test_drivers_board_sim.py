"""The IPC's BoardLink and the simulated board (morvarid_sim) over a real pty, no ROS:
arming, the thrust applied through the calibration both ways, acknowledgements, and the
board unplugged (its own watchdog stops the motors; it comes back)."""

from __future__ import annotations

import time

import pytest
import serial
from morvarid_common.diagnostics import OK
from morvarid_sim.board import BoardPort, make_sim_board
from morvarid_sim.ptys import DeviceSet

from morvarid_drivers import board
from morvarid_sim.config import SimConfig


def sim_board():
    return make_sim_board(SimConfig(thrust_source="board"))


def test_the_ipc_link_and_the_simulated_board_over_a_real_pty(tmp_path):
    """BoardLink -> pyserial -> pty -> BoardPort -> SimBoard and back: arming, the
    thrust applied, the acknowledgements, and the unplug fault."""
    devices = DeviceSet(tmp_path, ("board",))
    port = BoardPort(sim_board())
    link = board.make_link(board.MotorBoardConfig(port=str(tmp_path / "dev" / "board")))
    ser = serial.serial_for_url(str(tmp_path / "dev" / "board"), timeout=0.02)
    try:
        t = 0.0
        outs = []
        for _ in range(60):  # 0.6 s of sim time at 100 Hz
            t += 0.01
            thrust = port.exchange(devices, t)
            port.after_step(devices, t, None)
            data = ser.read(4096)
            outs += link.feed(data, t)
            for f in link.tick(t):
                ser.write(f)
            f = link.thrust(0, 60.0, t) or b""
            ser.write(f + (link.thrust(1, -30.0, t) or b""))
            time.sleep(0.002)
        assert port.board.state == "A"
        assert thrust[0] == pytest.approx(60.0, abs=0.5)
        assert thrust[1] == pytest.approx(-30.0, abs=0.5)
        applied = [o for o in outs if isinstance(o, board.AppliedPwm)]
        assert applied and applied[-1].ack.pwm_port == link.curves[0].pwm(60.0)
        assert link.status(t, True).level == OK
        port.set_inputs({"unplug": 2.0}, devices, t)
        assert not devices.devices["board"].is_open
        t0 = t
        while t < t0 + 0.6:
            t += 0.01
            thrust = port.exchange(devices, t)
        assert thrust == (0.0, 0.0) and port.board.state == "W"  # its own watchdog
        while t < t0 + 2.05:
            t += 0.01
            port.exchange(devices, t)
        assert devices.devices["board"].is_open and port.unplugs == 1
    finally:
        ser.close()
        devices.close()
