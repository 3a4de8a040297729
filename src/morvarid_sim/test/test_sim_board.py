"""The simulated motor board (morvarid_sim.board): watchdog, e-stop, arming, inputs and
the frames it sends. (The IPC's side talking to it over a real pty is in the drivers'
tests, test_drivers_board_sim.py: this package must not depend on the drivers.)"""

from __future__ import annotations

import pytest
from morvarid_common import board_protocol as bp
from morvarid_sim.board import make_sim_board

from morvarid_sim.config import SimConfig


def sim_board(**kw):
    return make_sim_board(SimConfig(thrust_source="board", **kw))


def cmd(seq, p, s) -> bytes:
    return bp.encode(bp.Command(seq, p, s))


def mode(seq, m) -> bytes:
    return bp.encode(bp.ModeCommand(seq, m))


def acks(data: bytes) -> list:
    return [bp.decode(line, bp.FROM_BOARD) for line in data.decode().split("\r\n") if line]


def armed_board():
    b = sim_board()
    b.feed(mode(0, "ARM"), 0.0)
    return b


def test_disarmed_board_applies_neutral_and_says_so():
    b = sim_board()
    (k,) = acks(b.feed(cmd(1, 1800, 1800), 0.0))
    assert k == bp.Ack(1, 1500, 1500, "D")
    assert b.thrust(0.0) == (0.0, 0.0)


def test_armed_board_applies_the_curve_in_reverse_and_clamps():
    b = armed_board()
    (k,) = acks(b.feed(cmd(1, 1713, 1950), 0.1))
    assert k == bp.Ack(1, 1713, 1900, "A")  # 1950 beyond the ESC range: 1900
    tp, ts = b.thrust(0.1)
    assert tp == pytest.approx(b.curves[0].thrust(1713)) and tp > 50.0
    assert ts == pytest.approx(150.0)


def test_watchdog_neutral_after_its_time_until_a_fresh_frame():
    b = armed_board()
    b.feed(cmd(1, 1800, 1800), 1.0)
    assert b.thrust(1.5)[0] > 0  # exactly the watchdog time: still running
    assert b.thrust(1.51) == (0.0, 0.0) and b.state == "W"
    assert b.counters.watchdog_trips == 1
    b.feed(cmd(2, 1800, 1800), 2.0)
    assert b.thrust(2.0)[0] > 0 and b.state == "A"


def test_estop_cuts_at_once_and_latches_until_reset_and_arm():
    b = armed_board()
    b.feed(cmd(1, 1800, 1800), 1.0)
    b.set_inputs({"estop": "press"})
    assert b.thrust(1.0) == (0.0, 0.0) and b.state == "E" and b.estop == "P"
    (k,) = acks(b.feed(mode(2, "RESET"), 1.1))  # refused while pressed
    assert k.state == "E" and b.counters.resets_refused == 1
    b.set_inputs({"estop": "release"})
    assert b.estop == "L"
    (k,) = acks(b.feed(cmd(3, 1800, 1800), 1.2))
    assert k == bp.Ack(3, 1500, 1500, "E")  # released, still latched: no restart
    b.feed(mode(4, "ARM"), 1.3)
    assert b.state == "E"  # arming does not clear the latch
    b.feed(mode(5, "RESET"), 1.4)
    assert b.state == "D" and b.thrust(1.4) == (0.0, 0.0)  # disarmed after a reset
    b.feed(mode(6, "ARM"), 1.5)
    b.feed(cmd(7, 1800, 1800), 1.5)
    assert b.state == "A" and b.thrust(1.5)[0] > 0


def test_bad_frames_are_refused_counted_and_do_not_move_the_motors():
    b = armed_board()
    assert b.feed(b"$PMRVC,1,1900,1900*00\r\n$PMRVC,2,1900\r\n\xff\xfe junk\r\n", 0.1) == b""
    assert b.counters.rx_bad == 2 and b.thrust(0.1) == (0.0, 0.0)
    st = [f for f in acks(b.frames(0.2)) if isinstance(f, bp.BoardStatus)]
    assert st[0].rx_bad == 2


def test_frames_rates_rc_failsafe_and_inputs():
    b = sim_board()
    kinds: dict = {}
    for i in range(100):  # one second at 100 Hz
        for f in acks(b.frames(i * 0.01)):
            kinds.setdefault(type(f).__name__, []).append(f)
    assert {k: len(v) for k, v in kinds.items()} == {
        "BoardStatus": 10,
        "Rc": 20,
        "Joystick": 20,
        "Motors": 10,
    }  # no battery given: no battery frame
    assert all(r.failsafe for r in kinds["Rc"])  # transmitter off
    b.set_inputs({"rc": {"on": True, "enable": True, "throttle": 0.5, "steer": -1.0}})
    b.set_inputs({"joystick": {"override": True, "x": 0.25, "y": "nonsense"}})
    frames = acks(b.frames(1.0))
    rc = next(f for f in frames if isinstance(f, bp.Rc))
    assert not rc.failsafe and rc.channels[0] == 1000 and rc.channels[2] == 1750
    assert rc.channels[4] == 1900
    joy = next(f for f in frames if isinstance(f, bp.Joystick))
    assert joy == bp.Joystick(True, 250, 0)
