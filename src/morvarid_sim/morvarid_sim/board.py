"""The simulated motor board: the board's side of docs/motor_board.md (pure, sim time).

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.board``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from morvarid_common import board_protocol as bp
from morvarid_common.framing import LineAssembler
from morvarid_common.pwm import ThrusterCurve, default_calibration_path, load_calibration

PWM_OUT = (1100, 1900)
PERIODS = {"S": 0.1, "R": 0.05, "J": 0.05, "T": 0.1, "B": 1.0}


def _clip(v, lo: float, hi: float) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return 0.0
    return min(hi, max(lo, v)) if math.isfinite(v) else 0.0


@dataclass
class SimInputs:
    rc_on: bool = False
    rc_enable: bool = False
    rc_throttle: float = 0.0
    rc_steer: float = 0.0
    joy_override: bool = False
    joy_x: float = 0.0
    joy_y: float = 0.0


@dataclass
class SimBoardCounters:
    rx_frames: int = 0
    commands: int = 0  # thrust command frames among rx_frames
    rx_bad: int = 0
    rx_bad_reasons: dict = field(default_factory=dict)
    acks: int = 0
    watchdog_trips: int = 0
    estops: int = 0
    resets: int = 0
    resets_refused: int = 0


class SimBoard:
    def __init__(self, port: ThrusterCurve, stbd: ThrusterCurve, watchdog: float = 0.5):
        if not (math.isfinite(watchdog) and watchdog > 0):
            raise ValueError(f"board watchdog must be > 0 s, got {watchdog}")
        self.curves = (port, stbd)
        self.watchdog = float(watchdog)
        self.neutral = (port.neutral, stbd.neutral)
        self.applied = self.neutral
        self.commanded = self.neutral
        self.armed = False
        self.estop = "N"
        self.tripped = False
        self.last_cmd_t: float | None = None
        self.inputs = SimInputs()
        self.counters = SimBoardCounters()
        self.assembler = LineAssembler(bp.MAX_LENGTH)
        self._due = dict.fromkeys(PERIODS, 0.0)

    @property
    def state(self) -> str:
        if self.estop != "N":
            return "E"
        if not self.armed:
            return "D"
        return "W" if self.tripped else "A"

    # ------------------------------------------------------------------ inputs
    def set_inputs(self, d: dict) -> None:
        """Simulated transmitter / joystick / e-stop button (module doc); bad keys ignored."""
        if not isinstance(d, dict):
            raise ValueError("board inputs are a mapping")
        i = self.inputs
        rc = d.get("rc")
        if isinstance(rc, dict):
            i.rc_on = bool(rc.get("on", i.rc_on))
            i.rc_enable = bool(rc.get("enable", i.rc_enable))
            i.rc_throttle = _clip(rc.get("throttle", i.rc_throttle), -1.0, 1.0)
            i.rc_steer = _clip(rc.get("steer", i.rc_steer), -1.0, 1.0)
        joy = d.get("joystick")
        if isinstance(joy, dict):
            i.joy_override = bool(joy.get("override", i.joy_override))
            i.joy_x = _clip(joy.get("x", i.joy_x), -1.0, 1.0)
            i.joy_y = _clip(joy.get("y", i.joy_y), -1.0, 1.0)
        es = d.get("estop")
        if es == "press":
            self.press_estop()
        elif es == "release":
            self.release_estop()

    def press_estop(self) -> None:
        if self.estop != "P":
            self.counters.estops += 1
        self.estop = "P"
        self.armed = False
        self.applied = self.neutral

    def release_estop(self) -> None:
        if self.estop == "P":
            self.estop = "L"

    # ------------------------------------------------------------------ IPC frames
    def feed(self, data: bytes, t: float) -> bytes:
        """Bytes from the IPC at sim time ``t``; returns the acknowledgements to send."""
        out = []
        for frame in self.assembler.feed(data):
            try:
                if frame.reject is not None:
                    raise bp.BadFrame(bp.Reason.TOO_LONG)
                f = bp.decode(frame.text, bp.TO_BOARD)
            except bp.BadFrame as exc:
                c = self.counters
                c.rx_bad += 1
                c.rx_bad_reasons[exc.reason.value] = c.rx_bad_reasons.get(exc.reason.value, 0) + 1
                continue
            self.counters.rx_frames += 1
            if isinstance(f, bp.Command):
                self.commanded = (f.pwm_port, f.pwm_stbd)
                self.counters.commands += 1
                self.last_cmd_t = t
                self.tripped = False
            else:
                self._mode(f.command)
            self._apply(t)
            self.counters.acks += 1
            out.append(bp.encode(bp.Ack(f.seq, *self.applied, self.state)))
        return b"".join(out)

    def _mode(self, cmd: str) -> None:
        if cmd == "ARM":
            if self.estop == "N":
                self.armed = True
        elif cmd == "DISARM":
            self.armed = False
        elif cmd == "RESET":
            if self.estop == "L":
                self.estop = "N"
                self.armed = False
                self.counters.resets += 1
            elif self.estop == "P":
                self.counters.resets_refused += 1

    def _apply(self, t: float) -> None:
        if self.armed and self.estop == "N" and self.last_cmd_t is not None:
            if t - self.last_cmd_t > self.watchdog:
                if not self.tripped:
                    self.counters.watchdog_trips += 1
                self.tripped = True
        if not self.armed or self.estop != "N" or self.tripped or self.last_cmd_t is None:
            self.applied = self.neutral
        else:
            lo, hi = PWM_OUT
            self.applied = tuple(int(min(hi, max(lo, p))) for p in self.commanded)

    def thrust(self, t: float) -> tuple[float, float]:
        """The thrust (N) of each thruster at ``t`` (after the watchdog and e-stop)."""
        self._apply(t)
        return (self.curves[0].thrust(self.applied[0]), self.curves[1].thrust(self.applied[1]))

    # ------------------------------------------------------------------ board frames
    def frames(self, t: float, battery=None) -> bytes:
        """The periodic frames due at sim time ``t``; ``battery`` a morvarid_model Battery."""
        out = []
        for k, period in PERIODS.items():
            if t + 1e-9 < self._due[k]:
                continue
            self._due[k] = t + period
            frame = self._frame(k, battery)
            if frame is not None:
                out.append(bp.encode(frame))
        return b"".join(out)

    def _frame(self, k: str, battery):
        i = self.inputs
        if k == "S":
            return bp.BoardStatus(
                self.state, self.estop, int(round(self.watchdog * 1000)), self.counters.rx_bad
            )
        if k == "R":
            if not i.rc_on:  # the receiver's failsafe: it lost the transmitter
                return bp.Rc(True, (None,) * bp.RC_CHANNELS)
            ch = [1500] * bp.RC_CHANNELS
            ch[0] = int(round(1500 + 500 * i.rc_steer))
            ch[2] = int(round(1500 + 500 * i.rc_throttle))
            ch[4] = 1900 if i.rc_enable else 1100
            return bp.Rc(False, tuple(ch))
        if k == "J":
            return bp.Joystick(
                i.joy_override, int(round(1000 * i.joy_x)), int(round(1000 * i.joy_y))
            )
        if k == "T":
            # no RPM sensor; current from thrust (~ |T|^1.5, 20 A at 150 N: an estimate)
            amps = [
                20.0 * (abs(c.thrust(p)) / 150.0) ** 1.5
                for c, p in zip(self.curves, self.applied, strict=True)
            ]
            return bp.Motors(None, None, amps[0], amps[1])
        if battery is None:
            return None
        return bp.Battery(
            float(battery.voltage),
            float(battery.current),
            float(battery.charge_ah),
            100.0 * float(battery.soc),
        )


def make_sim_board(cfg) -> SimBoard:
    """The simulated board of a ``SimConfig`` (``board_*`` parameters)."""
    curves = []
    for path, rev in (
        (cfg.board_calibration_port, cfg.board_reverse_port),
        (cfg.board_calibration_stbd, cfg.board_reverse_stbd),
    ):
        curves.append(ThrusterCurve(load_calibration(path or default_calibration_path()), rev))
    return SimBoard(curves[0], curves[1], cfg.board_watchdog)


class BoardPort:
    """The simulated board on its pty (``name`` in a ``ptys.DeviceSet``), unplugged and
    plugged back in on sim time (``{"unplug": seconds}`` among the inputs)."""

    def __init__(self, board: SimBoard, name: str = "board"):
        self.board = board
        self.name = name
        self.unplugged_until: float | None = None
        self.unplugs = 0
        self.bytes_in = 0

    def set_inputs(self, d: dict, devices, t: float) -> None:
        self.board.set_inputs(d)
        secs = d.get("unplug") if isinstance(d, dict) else None
        if secs is not None:
            secs = _clip(secs, 0.0, 3600.0)
            if secs > 0:
                devices.set_present(self.name, False)
                self.unplugged_until = t + secs
                self.unplugs += 1

    def exchange(self, devices, t: float) -> tuple[float, float]:
        """Before a step: plug back in when due, read the IPC's frames, acknowledge them;
        the thrust (N) of both thrusters for the step."""
        if self.unplugged_until is not None and t >= self.unplugged_until:
            devices.set_present(self.name, True)
            self.unplugged_until = None
        dev = devices.devices[self.name]
        data = dev.read()
        if data:
            self.bytes_in += len(data)
            acks = self.board.feed(data, t)
            if acks:
                dev.write(acks)
        return self.board.thrust(t)

    def after_step(self, devices, t: float, battery) -> None:
        data = self.board.frames(t, battery)
        if data:
            devices.write(self.name, data)

    def status_values(self) -> dict:
        b, c = self.board, self.board.counters
        return {
            "state": b.state,
            "estop": b.estop,
            "applied_pwm": f"{b.applied[0]},{b.applied[1]}",
            "watchdog_s": b.watchdog,
            "rx_frames": c.rx_frames,
            "rx_bad": c.rx_bad,
            **{f"rx_bad_{k}": n for k, n in sorted(c.rx_bad_reasons.items())},
            "acks": c.acks,
            "watchdog_trips": c.watchdog_trips,
            "estops": c.estops,
            "resets": c.resets,
            "unplugs": self.unplugs,
            "plugged": self.unplugged_until is None,
            "rc_on": b.inputs.rc_on,
            "rc_enable": b.inputs.rc_enable,
            "joystick_override": b.inputs.joy_override,
        }
