"""The motor board's serial protocol, both directions (pure; docs/motor_board.md).

ASCII sentences with NMEA 0183 framing: ``$`` + payload + ``*`` + two hex digits (the
8-bit XOR of the payload, as the IMU's ``$VNYMR``) + CR LF, at most 80 characters from
``$`` through the checksum. Every sentence has the proprietary address ``PMRV`` (``P``
+ the manufacturer code ``MRV``) followed by one letter naming the sentence. A sentence
without a checksum is always refused: these frames move motors.

Design notes: ``docs/design/common.md``, section ``morvarid_common.board_protocol``.
"""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

from .framing import nmea_checksum, split_checksum

ADDRESS = "PMRV"
PWM_MIN, PWM_MAX, PWM_NEUTRAL = 1000, 2000, 1500
SEQ_MOD = 65536
STATES = ("A", "D", "E", "W")
ESTOPS = ("N", "P", "L")
MODE_COMMANDS = ("ARM", "DISARM", "RESET")
RC_CHANNELS = 8
MAX_LENGTH = 80


class Reason(enum.StrEnum):
    """Why a frame was refused (the diagnostics counter names)."""

    BAD_CHECKSUM = "bad_checksum"
    NO_CHECKSUM = "no_checksum"
    MALFORMED = "malformed"  # checksum field or characters not ASCII printable
    UNSUPPORTED = "unsupported"  # another address, or a sentence this side does not read
    BAD_FIELD = "bad_field"  # wrong field count, not a number
    OUT_OF_RANGE = "out_of_range"
    TOO_LONG = "too_long"


class BadFrame(Exception):
    def __init__(self, reason: Reason, detail: str = ""):
        super().__init__(f"{reason.value}: {detail}" if detail else reason.value)
        self.reason = reason
        self.detail = detail


class Command(NamedTuple):  # C
    seq: int
    pwm_port: int
    pwm_stbd: int


class ModeCommand(NamedTuple):  # M
    seq: int
    command: str


class Ack(NamedTuple):  # K
    seq: int
    pwm_port: int
    pwm_stbd: int
    state: str


class BoardStatus(NamedTuple):  # S
    state: str
    estop: str
    watchdog_ms: int
    rx_bad: int


class Rc(NamedTuple):  # R
    failsafe: bool
    channels: tuple  # RC_CHANNELS ints (us) or None each


class Joystick(NamedTuple):  # J
    override: bool
    x: int
    y: int


class Battery(NamedTuple):  # B
    voltage: float | None
    current: float | None
    charge: float | None
    soc: float | None  # percent


class Motors(NamedTuple):  # T
    rpm_port: float | None
    rpm_stbd: float | None
    amps_port: float | None
    amps_stbd: float | None


TO_BOARD = {"C": Command, "M": ModeCommand}
FROM_BOARD = {"K": Ack, "S": BoardStatus, "R": Rc, "J": Joystick, "B": Battery, "T": Motors}
LETTER = {cls: k for k, cls in {**TO_BOARD, **FROM_BOARD}.items()}


# ---------------------------------------------------------------------- encoding
def _opt(v: float | None, fmt: str) -> str:
    return "" if v is None else format(v, fmt)


def payload(frame) -> str:
    """The text between ``$`` and ``*`` of ``frame``."""
    k = LETTER[type(frame)]
    if k == "C":
        body = f"{frame.seq},{frame.pwm_port},{frame.pwm_stbd}"
    elif k == "M":
        body = f"{frame.seq},{frame.command}"
    elif k == "K":
        body = f"{frame.seq},{frame.pwm_port},{frame.pwm_stbd},{frame.state}"
    elif k == "S":
        body = f"{frame.state},{frame.estop},{frame.watchdog_ms},{frame.rx_bad}"
    elif k == "R":
        chans = ",".join("" if c is None else str(int(c)) for c in frame.channels)
        body = f"{int(frame.failsafe)},{chans}"
    elif k == "J":
        body = f"{int(frame.override)},{frame.x},{frame.y}"
    elif k == "B":
        body = ",".join(
            (
                _opt(frame.voltage, ".2f"),
                _opt(frame.current, ".2f"),
                _opt(frame.charge, ".2f"),
                _opt(frame.soc, ".1f"),
            )
        )
    else:
        body = ",".join(
            (
                _opt(frame.rpm_port, ".0f"),
                _opt(frame.rpm_stbd, ".0f"),
                _opt(frame.amps_port, ".2f"),
                _opt(frame.amps_stbd, ".2f"),
            )
        )
    return f"{ADDRESS}{k},{body}"


def encode(frame) -> bytes:
    """``frame`` as a sentence with its checksum and CR LF."""
    p = payload(frame)
    return f"${p}*{nmea_checksum(p):02X}\r\n".encode("ascii")


# ---------------------------------------------------------------------- decoding
def _int(s: str, lo: int, hi: int, name: str) -> int:
    s = s.strip()
    if not s or not (s.isdigit() or (s[0] == "-" and s[1:].isdigit())):
        raise BadFrame(Reason.BAD_FIELD, f"{name} {s[:12]!r} is not an integer")
    v = int(s)
    if not lo <= v <= hi:
        raise BadFrame(Reason.OUT_OF_RANGE, f"{name} {v} not in {lo}..{hi}")
    return v


def _float(s: str, lo: float, hi: float, name: str) -> float | None:
    s = s.strip()
    if not s:
        return None
    try:
        v = float(s)
    except ValueError:
        raise BadFrame(Reason.BAD_FIELD, f"{name} {s[:12]!r} is not a number") from None
    if not math.isfinite(v) or not lo <= v <= hi:
        raise BadFrame(Reason.OUT_OF_RANGE, f"{name} {s[:12]} not in {lo:g}..{hi:g}")
    return v


def _flag(s: str, name: str) -> bool:
    if s not in ("0", "1"):
        raise BadFrame(Reason.BAD_FIELD, f"{name} {s[:8]!r} is not 0 or 1")
    return s == "1"


def _choice(s: str, choices, name: str) -> str:
    if s not in choices:
        raise BadFrame(Reason.BAD_FIELD, f"{name} {s[:8]!r} not one of {','.join(choices)}")
    return s


def _count(f: list, n: int, k: str) -> None:
    if len(f) != n:
        raise BadFrame(Reason.BAD_FIELD, f"{ADDRESS}{k} has {len(f)} fields, not {n}")


def _parse(k: str, f: list):
    seq = (0, SEQ_MOD - 1)
    if k == "C":
        _count(f, 3, k)
        return Command(
            _int(f[0], *seq, "seq"),
            _int(f[1], PWM_MIN, PWM_MAX, "pwm_port"),
            _int(f[2], PWM_MIN, PWM_MAX, "pwm_stbd"),
        )
    if k == "M":
        _count(f, 2, k)
        return ModeCommand(_int(f[0], *seq, "seq"), _choice(f[1], MODE_COMMANDS, "command"))
    if k == "K":
        _count(f, 4, k)
        return Ack(
            _int(f[0], *seq, "seq"),
            _int(f[1], PWM_MIN, PWM_MAX, "pwm_port"),
            _int(f[2], PWM_MIN, PWM_MAX, "pwm_stbd"),
            _choice(f[3], STATES, "state"),
        )
    if k == "S":
        _count(f, 4, k)
        return BoardStatus(
            _choice(f[0], STATES, "state"),
            _choice(f[1], ESTOPS, "estop"),
            _int(f[2], 1, 60000, "watchdog_ms"),
            _int(f[3], 0, 2**31 - 1, "rx_bad"),
        )
    if k == "R":
        _count(f, 1 + RC_CHANNELS, k)
        chans = tuple(
            None if not c.strip() else _int(c, 800, 2200, f"ch{i + 1}") for i, c in enumerate(f[1:])
        )
        return Rc(_flag(f[0], "failsafe"), chans)
    if k == "J":
        _count(f, 3, k)
        return Joystick(
            _flag(f[0], "override"), _int(f[1], -1000, 1000, "x"), _int(f[2], -1000, 1000, "y")
        )
    if k == "B":
        _count(f, 4, k)
        return Battery(
            _float(f[0], 0.0, 100.0, "voltage"),
            _float(f[1], -1000.0, 1000.0, "current"),
            _float(f[2], 0.0, 10000.0, "charge"),
            _float(f[3], 0.0, 100.0, "soc"),
        )
    _count(f, 4, k)
    return Motors(
        _float(f[0], -20000.0, 20000.0, "rpm_port"),
        _float(f[1], -20000.0, 20000.0, "rpm_stbd"),
        _float(f[2], -500.0, 500.0, "amps_port"),
        _float(f[3], -500.0, 500.0, "amps_stbd"),
    )


def decode(text: str, accept: dict = FROM_BOARD):
    """One sentence candidate -> a frame tuple of one of the ``accept`` kinds.

    Raises ``BadFrame`` (with its ``Reason``) for anything else; never another error.
    """
    if len(text) > MAX_LENGTH:
        raise BadFrame(Reason.TOO_LONG, f"{len(text)} characters > {MAX_LENGTH}")
    if text[:1] != "$":
        raise BadFrame(Reason.UNSUPPORTED, "start delimiter is not '$'")
    cs = split_checksum(text)
    if cs.status == "bad":
        raise BadFrame(Reason.BAD_CHECKSUM, cs.detail)
    if cs.status == "missing":
        raise BadFrame(Reason.NO_CHECKSUM, "sentence without checksum")
    if cs.status == "malformed":
        raise BadFrame(Reason.MALFORMED, cs.detail)
    p = cs.payload
    if not (p.isascii() and p.isprintable()):
        raise BadFrame(Reason.MALFORMED, "non-ASCII or control characters")
    fields = p.split(",")
    address = fields[0]
    if len(address) != 5 or not address.startswith(ADDRESS):
        raise BadFrame(Reason.UNSUPPORTED, f"address {address[:10]!r}")
    k = address[4]
    if k not in accept:
        raise BadFrame(Reason.UNSUPPORTED, f"{address} is not read on this side")
    return _parse(k, fields[1:])
