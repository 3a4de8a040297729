"""The IPC's side of the motor board: a pure state machine (no rclpy; docs/motor_board.md).

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.board``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from morvarid_common import board_protocol as bp
from morvarid_common.config import param
from morvarid_common.diagnostics import ERROR, OK, WARN, Status
from morvarid_common.framing import LineAssembler
from morvarid_common.pwm import ThrusterCurve, default_calibration_path, load_calibration


@dataclass(frozen=True)
class MotorBoardConfig:
    """motor_board_node parameters."""

    port: str = param("/dev/ttyUSB4", "serial device, pty or pyserial URL of the motor board")
    baud: int = param(115200, "serial baud rate (ignored by ptys and socket:// URLs)")
    calibration_port: str = param(
        "",
        "thrust-vs-PWM file of the port thruster; '' = morvarid_common/config/thruster_default.yaml",
    )
    calibration_stbd: str = param("", "thrust-vs-PWM file of the starboard thruster; '' = default")
    reverse_port: bool = param(False, "port thruster turns the other way (pulse mirrored)")
    reverse_stbd: bool = param(False, "starboard thruster turns the other way")
    min_thrust: float = param(0.5, "N: a thrust of smaller magnitude is sent as neutral")
    rate: float = param(20.0, "Hz: frames repeated at this rate while the mixer is quiet")
    command_timeout: float = param(
        0.5, "s: a mixer command older than this is replaced by neutral (mixer gone)"
    )
    stale_timeout: float = param(0.3, "s without a valid board frame before diagnostics WARN")
    lost_timeout: float = param(1.0, "s without a valid board frame before diagnostics ERROR")
    arm_on_connect: bool = param(True, "ask the board to arm whenever it reports disarmed")
    rc_steer_channel: int = param(1, "RC channel (1-8) of the steering stick")
    rc_throttle_channel: int = param(3, "RC channel (1-8) of the throttle stick")
    rc_enable_channel: int = param(5, "RC channel (1-8) of the switch that gives RC control")
    rc_enable_us: int = param(1700, "us: the enable channel at or above this gives RC control")
    rc_center_us: int = param(1500, "us: stick centre")
    rc_span_us: int = param(500, "us: stick travel from centre to full deflection")
    rc_deadzone_us: int = param(25, "us: stick dead zone around the centre")
    joystick_deadzone: int = param(50, "joystick dead zone, of 1000")
    max_surge_ahead: float = param(200.0, "N: tau_u at full stick ahead")
    max_surge_astern: float = param(100.0, "N: |tau_u| at full stick astern")
    max_yaw: float = param(60.0, "N m: |tau_r| at full steering")
    battery_location: str = param("motor board", "BatteryState.location of the battery readings")
    reconnect_initial: float = param(0.5, "s: first retry delay after the port failed")
    reconnect_max: float = param(5.0, "s: longest retry delay")
    read_timeout: float = param(0.05, "s: serial read timeout of the reader thread")

    def validate(self) -> None:
        if not self.port:
            raise ValueError("port must not be empty")
        if self.baud <= 0:
            raise ValueError("baud must be > 0")
        for name in ("rate", "command_timeout", "max_surge_ahead", "max_surge_astern", "max_yaw"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0, got {v}")
        if not 0 < self.stale_timeout <= self.lost_timeout:
            raise ValueError("need 0 < stale_timeout <= lost_timeout")
        if not 0 < self.reconnect_initial <= self.reconnect_max:
            raise ValueError("need 0 < reconnect_initial <= reconnect_max")
        if not 0 < self.read_timeout <= 1.0:
            raise ValueError("read_timeout must be in (0, 1] s")
        for name in ("rc_steer_channel", "rc_throttle_channel", "rc_enable_channel"):
            if not 1 <= getattr(self, name) <= bp.RC_CHANNELS:
                raise ValueError(f"{name} must be in 1..{bp.RC_CHANNELS}")
        if not 0 < self.rc_span_us <= 1000 or not 0 <= self.rc_deadzone_us < self.rc_span_us:
            raise ValueError("need 0 < rc_span_us <= 1000 and 0 <= rc_deadzone_us < rc_span_us")
        if not 0 <= self.joystick_deadzone < 1000:
            raise ValueError("joystick_deadzone must be in 0..999")


class Wrench(NamedTuple):
    source: str  # "manual" or "rc"
    tau_u: float
    tau_r: float


class BatteryReading(NamedTuple):
    battery: bp.Battery


class AppliedPwm(NamedTuple):
    ack: bp.Ack
    latency: float | None  # s from our frame to its acknowledgement


class EstopState(NamedTuple):
    active: bool
    state: str  # board state A/D/E/W
    estop: str  # N/P/L


def _stick(v: float, dead: float, span: float) -> float:
    """Centred stick value -> -1..1 with a dead zone (rescaled, so no jump at its edge)."""
    a = abs(v)
    if a <= dead:
        return 0.0
    return math.copysign(min(1.0, (a - dead) / (span - dead)), v)


class BoardLink:
    """See the module docstring."""

    def __init__(self, cfg: MotorBoardConfig, port: ThrusterCurve, stbd: ThrusterCurve):
        cfg.validate()
        self.cfg = cfg
        self.curves = (port, stbd)
        self.assembler = LineAssembler(bp.MAX_LENGTH)
        self.rejected = {r: 0 for r in bp.Reason}
        self.good = {k: 0 for k in bp.FROM_BOARD}
        self.last_error = ""
        self.seq = 0
        self.thrust_n = [0.0, 0.0]
        self.thrust_t: list[float | None] = [None, None]
        self._fresh = [False, False]
        self.bad_thrust = 0
        self.frames_sent = 0
        self.neutral_sent = 0  # frames sent neutral because the mixer's command was old
        self.last_sent_t: float | None = None
        self.sent_pwm = (port.neutral, stbd.neutral)
        self.last_rx_t: float | None = None
        self.first_t: float | None = None
        self.status_frame: bp.BoardStatus | None = None
        self.ack: bp.Ack | None = None
        self.rc: bp.Rc | None = None
        self.joystick: bp.Joystick | None = None
        self.battery: bp.Battery | None = None
        self.motors: bp.Motors | None = None
        self.want_armed = bool(cfg.arm_on_connect)
        self._last_arm_t: float | None = None
        self.arm_requests = 0
        self._estop_key: tuple | None = None
        self._pending: dict[int, float] = {}  # seq -> time sent
        self.acks = 0
        self.missed_acks = 0
        self.ack_latency: float | None = None
        self.counts = {"rc_failsafe": 0, "rc_published": 0, "manual_published": 0}

    # ------------------------------------------------------------------ IPC -> board
    def thrust(self, side: int, newtons: float, t: float) -> bytes | None:
        """A mixer command for ``side`` (0 port, 1 stbd); the frame to send, if one is due."""
        if not math.isfinite(newtons):
            self.bad_thrust += 1
            newtons = 0.0
        self.thrust_n[side] = float(newtons)
        self.thrust_t[side] = t
        self._fresh[side] = True
        if self._fresh[0] and self._fresh[1]:
            return self._command(t)
        return None

    def _pwm(self, side: int, t: float) -> int:
        ts = self.thrust_t[side]
        if ts is None or t - ts > self.cfg.command_timeout:
            return self.curves[side].neutral
        return self.curves[side].pwm(self.thrust_n[side])

    def _next_seq(self, t: float) -> int:
        seq = self.seq
        self.seq = (seq + 1) % bp.SEQ_MOD
        if len(self._pending) > 64:  # acknowledgements that never came
            for s in sorted(self._pending, key=self._pending.get)[:32]:
                del self._pending[s]
                self.missed_acks += 1
        self._pending[seq] = t
        return seq

    def _command(self, t: float) -> bytes:
        self._fresh = [False, False]
        pp, ps = self._pwm(0, t), self._pwm(1, t)
        if (pp, ps) == (self.curves[0].neutral, self.curves[1].neutral) and any(
            ts is not None and t - ts > self.cfg.command_timeout for ts in self.thrust_t
        ):
            self.neutral_sent += 1
        self.sent_pwm = (pp, ps)
        self.last_sent_t = t
        self.frames_sent += 1
        return bp.encode(bp.Command(self._next_seq(t), pp, ps))

    def tick(self, t: float) -> list[bytes]:
        """The timer: repeat the command when quiet, arm when wanted. Frames to send."""
        if self.first_t is None:
            self.first_t = t
        out = []
        if self.last_sent_t is None or t - self.last_sent_t >= 0.999 / self.cfg.rate:
            out.append(self._command(t))
        st = self.status_frame
        if (
            self.want_armed
            and st is not None
            and self.link_up(t)
            and st.state == "D"
            and st.estop == "N"
            and (self._last_arm_t is None or t - self._last_arm_t >= 0.5)
        ):
            self._last_arm_t = t
            self.arm_requests += 1
            out.append(bp.encode(bp.ModeCommand(self._next_seq(t), "ARM")))
        return out

    def request(self, name: str, t: float) -> tuple[bool, str, bytes | None]:
        """An operator request: arm | disarm | reset (the e-stop latch)."""
        name = (name or "").strip().lower()
        if name == "arm":
            self.want_armed = True
            return True, "arming", bp.encode(bp.ModeCommand(self._next_seq(t), "ARM"))
        if name == "disarm":
            self.want_armed = False
            return True, "disarming", bp.encode(bp.ModeCommand(self._next_seq(t), "DISARM"))
        if name == "reset":
            st = self.status_frame
            if st is not None and st.estop == "P":
                return False, "the e-stop button is still pressed", None
            return True, "e-stop reset sent", bp.encode(bp.ModeCommand(self._next_seq(t), "RESET"))
        return False, f"unknown request {name[:20]!r} (arm, disarm, reset)", None

    # ------------------------------------------------------------------ board -> IPC
    def feed(self, data: bytes, t: float) -> list:
        if self.first_t is None:
            self.first_t = t
        out: list = []
        for frame in self.assembler.feed(data):
            try:
                if frame.reject is not None:
                    raise bp.BadFrame(bp.Reason.TOO_LONG, f"{len(frame.text)} characters")
                f = bp.decode(frame.text, bp.FROM_BOARD)
            except bp.BadFrame as exc:
                self.rejected[exc.reason] += 1
                snippet = frame.text if len(frame.text) <= 40 else frame.text[:37] + "..."
                self.last_error = f"{exc.reason.value}: {exc.detail} [{snippet!r}]"
                continue
            self.good[bp.LETTER[type(f)]] += 1
            self.last_rx_t = t
            self._handle(f, t, out)
        return out

    def _handle(self, f, t: float, out: list) -> None:
        cfg = self.cfg
        if isinstance(f, bp.Ack):
            self.ack = f
            self.acks += 1
            sent = self._pending.pop(f.seq, None)
            latency = None if sent is None else max(0.0, t - sent)
            if latency is not None:
                self.ack_latency = latency
            out.append(AppliedPwm(f, latency))
            self._estop(f.state, None, out)
        elif isinstance(f, bp.BoardStatus):
            self.status_frame = f
            self._estop(f.state, f.estop, out)
        elif isinstance(f, bp.Rc):
            self.rc = f
            if f.failsafe:
                self.counts["rc_failsafe"] += 1
                return
            ch = f.channels
            en = ch[cfg.rc_enable_channel - 1]
            steer, thr = ch[cfg.rc_steer_channel - 1], ch[cfg.rc_throttle_channel - 1]
            if en is None or steer is None or thr is None or en < cfg.rc_enable_us:
                return
            dead, span = cfg.rc_deadzone_us, cfg.rc_span_us
            y = _stick(thr - cfg.rc_center_us, dead, span)
            x = _stick(steer - cfg.rc_center_us, dead, span)
            self.counts["rc_published"] += 1
            out.append(self._wrench("rc", x, y))
        elif isinstance(f, bp.Joystick):
            self.joystick = f
            if not f.override:
                return
            dead = cfg.joystick_deadzone
            self.counts["manual_published"] += 1
            out.append(self._wrench("manual", _stick(f.x, dead, 1000), _stick(f.y, dead, 1000)))
        elif isinstance(f, bp.Battery):
            self.battery = f
            out.append(BatteryReading(f))
        elif isinstance(f, bp.Motors):
            self.motors = f

    def _wrench(self, source: str, x: float, y: float) -> Wrench:
        cfg = self.cfg
        tau_u = y * (cfg.max_surge_ahead if y >= 0 else cfg.max_surge_astern)
        return Wrench(source, tau_u, -x * cfg.max_yaw)

    def _estop(self, state: str, estop: str | None, out: list) -> None:
        if estop is None:  # an acknowledgement: the e-stop switch as last reported
            estop = self._estop_key[2] if self._estop_key else "N"
        key = (state == "E" or estop != "N", state, estop)
        if key != self._estop_key:
            self._estop_key = key
            out.append(EstopState(*key))

    def link_up(self, t: float) -> bool:
        return self.last_rx_t is not None and t - self.last_rx_t <= self.cfg.lost_timeout

    def link_reset(self) -> None:
        """The port was reopened: drop the partial line (the board may have rebooted)."""
        self.assembler.reset()
        self._pending.clear()

    # ------------------------------------------------------------------ diagnostics
    def status(self, t: float, connected: bool, port_error: str = "", extra=None) -> Status:
        cfg = self.cfg
        age = None if self.last_rx_t is None else max(0.0, t - self.last_rx_t)
        cmd_ages = [None if ts is None else round(max(0.0, t - ts), 3) for ts in self.thrust_t]
        st, ack = self.status_frame, self.ack
        values: dict = {
            "port": cfg.port,
            "connected": connected,
            "port_error": port_error,
            "link": "up" if self.link_up(t) else "down",
            "frame_age_s": "never" if age is None else f"{age:.2f}",
            "command_age_port_s": "never" if cmd_ages[0] is None else cmd_ages[0],
            "command_age_stbd_s": "never" if cmd_ages[1] is None else cmd_ages[1],
            "bytes": self.assembler.bytes,
            "junk_bytes": self.assembler.junk_bytes,
            "frames_sent": self.frames_sent,
            "neutral_sent_mixer_silent": self.neutral_sent,
            "seq": self.seq,
            "sent_pwm_port": self.sent_pwm[0],
            "sent_pwm_stbd": self.sent_pwm[1],
            "applied_pwm_port": ack.pwm_port if ack else "none",
            "applied_pwm_stbd": ack.pwm_stbd if ack else "none",
            "acks": self.acks,
            "missed_acks": self.missed_acks,
            "ack_latency_ms": "none"
            if self.ack_latency is None
            else f"{1000 * self.ack_latency:.1f}",
            "board_state": st.state if st else "unknown",
            "estop": st.estop if st else "unknown",
            "board_watchdog_ms": st.watchdog_ms if st else "unknown",
            "board_rx_bad": st.rx_bad if st else "unknown",
            "arm_requests": self.arm_requests,
            "bad_thrust_commands": self.bad_thrust,
            "rc_failsafe": self.rc.failsafe if self.rc else "no RC frame",
            "manual_override": self.joystick.override if self.joystick else "no joystick frame",
            "battery_voltage": "none"
            if self.battery is None or self.battery.voltage is None
            else self.battery.voltage,
            "calibration_port": self.curves[0].cal.name
            + ("" if self.curves[0].cal.measured else " [DEFAULT, not measured]"),
            "calibration_stbd": self.curves[1].cal.name
            + ("" if self.curves[1].cal.measured else " [DEFAULT, not measured]"),
            **self.counts,
        }
        if self.motors is not None:
            m = self.motors
            for k, v in zip(bp.Motors._fields, m, strict=True):
                values[k] = "not measured" if v is None else v
        for k, n in self.good.items():
            values[f"good_{bp.ADDRESS}{k}"] = n
        for r in bp.Reason:
            values[f"rejected_{r.value}"] = self.rejected[r]
        values["last_error"] = self.last_error
        if extra:
            values.update(extra)
        since = 0.0 if self.first_t is None else t - self.first_t
        if not connected:
            level, msg = ERROR, f"board port not open: {port_error or 'opening'}"
        elif age is None:
            level, msg = (
                (ERROR, "board silent: no valid frame")
                if since > cfg.lost_timeout
                else (
                    WARN,
                    "waiting for the board",
                )
            )
        elif age > cfg.lost_timeout:
            level, msg = ERROR, f"board silent for {age:.1f} s"
        elif st is not None and (st.state == "E" or st.estop != "N"):
            what = "pressed" if st.estop == "P" else "latched: reset needed"
            level, msg = ERROR, f"e-stop {what}: motors cut"
        elif age > cfg.stale_timeout:
            level, msg = WARN, f"board stale: no valid frame for {age:.1f} s"
        elif st is not None and st.state == "D":
            level, msg = WARN, "board disarmed"
        elif st is not None and st.state == "W":
            level, msg = WARN, "board watchdog holds neutral (no fresh command)"
        else:
            level, msg = OK, "board ok"
        return Status(level=level, message=msg, values=values, name="board")


def curves(cfg: MotorBoardConfig) -> tuple[ThrusterCurve, ThrusterCurve]:
    """The two thrusters' curves from their calibration files (ValueError if bad)."""
    out = []
    for path, rev in (
        (cfg.calibration_port, cfg.reverse_port),
        (cfg.calibration_stbd, cfg.reverse_stbd),
    ):
        cal = load_calibration(path or default_calibration_path())
        out.append(ThrusterCurve(cal, rev, cfg.min_thrust))
    return out[0], out[1]


def make_link(cfg: MotorBoardConfig) -> BoardLink:
    return BoardLink(cfg, *curves(cfg))


class BoardPort:
    """``BoardLink`` on a serial port (``serial_io.SerialReader``), rclpy-free: the
    reader thread drains and hands each output to ``publish(output, t)`` (under one lock
    with the node's calls, so the link is never used by two threads at once); port
    events go to ``log(text)``. Receive times come from ``clock()`` (the node clock);
    while it is 0 (sim time before the first /clock) frames are parsed but not
    published."""

    def __init__(self, cfg: MotorBoardConfig, clock, publish, log, name: str = "board"):
        import threading

        from .serial_io import SerialReader

        self.link = make_link(cfg)
        self.clock, self.publish, self.log = clock, publish, log
        self._lock = threading.Lock()
        self.reader = SerialReader(
            cfg.port, cfg.baud, clock, self._wakeup, cfg.read_timeout,
            cfg.reconnect_initial, cfg.reconnect_max, name=name,
        )  # fmt: skip

    def start(self) -> BoardPort:
        self.reader.start()
        return self

    def _send(self, frames) -> None:
        for f in frames:
            if f is not None:
                self.reader.write(f)

    def thrust(self, side: int, newtons: float) -> None:
        with self._lock:
            self._send([self.link.thrust(side, newtons, self.clock())])

    def tick(self) -> None:
        with self._lock:
            self._send(self.link.tick(self.clock()))

    def request(self, name: str) -> tuple[bool, str]:
        with self._lock:
            ok, reason, frame = self.link.request(name, self.clock())
            self._send([frame])
        return ok, reason

    def _wakeup(self) -> None:  # in the reader thread: errors logged, reading goes on
        try:
            self.drain()
        except Exception as exc:
            self.log(f"drain failed: {exc!r}")

    def drain(self) -> None:
        from .serial_io import PortEvent

        with self._lock:
            for t, item in self.reader.drain():
                if isinstance(item, PortEvent):
                    self.log(item.text)
                    if item.kind == "opened" and item.opens > 1:
                        self.link.link_reset()
                elif t > 0.0:
                    for out in self.link.feed(item, t):
                        self.publish(out, t)

    def status(self) -> Status:
        self.drain()
        ps = self.reader.state()
        with self._lock:
            return self.link.status(
                self.clock(), ps.connected, ps.last_error, {"port_opens": ps.opens}
            )

    def close(self) -> None:
        self.reader.close()
