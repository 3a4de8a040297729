"""The motor board's protocol, thrust calibration and the IPC-side state machine (pure).

- golden frames both ways (docs/motor_board.md): each literal sentence decodes to its
  frame and the frame encodes to the same bytes; the checksums are checked here with an
  independent XOR;
- every framing and field fault is refused under its own reason and counted;
- hypothesis: any bytes in any chunks never raise, and no byte stream that is not a
  valid board frame produces a stick command, a battery reading or changes the pulse
  widths the IPC sends (no motion from a bad frame);
- thrust <-> PWM: dead band skipped, saturation, reverse, round trip;
- the link: pairs of mixer commands -> C frames with sequence numbers, quiet mixer ->
  repeats, dead mixer -> neutral, arming, e-stop reset, RC / joystick gating, the
  diagnostics levels.
"""

from __future__ import annotations

import functools
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from morvarid_common import board_protocol as bp
from morvarid_common.diagnostics import ERROR, OK, WARN
from morvarid_common.pwm import (
    Calibration,
    ThrusterCurve,
    default_calibration_path,
    load_calibration,
)

from morvarid_drivers import board

FUZZ = settings(
    deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)

# (sentence as on the wire, frame) - both directions
GOLDEN_TO_BOARD = [
    (b"$PMRVC,7,1713,1689*43\r\n", bp.Command(7, 1713, 1689)),
    (b"$PMRVM,8,ARM*32\r\n", bp.ModeCommand(8, "ARM")),
    (b"$PMRVM,65535,RESET*31\r\n", bp.ModeCommand(65535, "RESET")),
]
GOLDEN_FROM_BOARD = [
    (b"$PMRVK,7,1713,1689,A*26\r\n", bp.Ack(7, 1713, 1689, "A")),
    (b"$PMRVS,E,L,500,3*45\r\n", bp.BoardStatus("E", "L", 500, 3)),
    (
        b"$PMRVR,0,1500,1500,1800,1500,1900,1500,1500,1500*56\r\n",
        bp.Rc(False, (1500, 1500, 1800, 1500, 1900, 1500, 1500, 1500)),
    ),
    (b"$PMRVR,1,,,,,,,,*56\r\n", bp.Rc(True, (None,) * 8)),
    (b"$PMRVJ,1,-250,600*62\r\n", bp.Joystick(True, -250, 600)),
    (b"$PMRVB,52.40,12.50,148.20,92.6*5C\r\n", bp.Battery(52.4, 12.5, 148.2, 92.6)),
    (b"$PMRVB,51.00,,,*71\r\n", bp.Battery(51.0, None, None, None)),
    (b"$PMRVT,,,3.21,2.95*43\r\n", bp.Motors(None, None, 3.21, 2.95)),
]


def xor(payload: bytes) -> int:
    return functools.reduce(lambda a, b: a ^ b, payload, 0)


@pytest.mark.parametrize("wire,frame", GOLDEN_TO_BOARD + GOLDEN_FROM_BOARD)
def test_golden_frames_both_ways(wire, frame):
    text = wire.decode().rstrip("\r\n")
    body, cs = text[1:].split("*")
    assert int(cs, 16) == xor(body.encode())  # independent of the module's checksum
    assert bp.encode(frame) == wire
    accept = bp.TO_BOARD if type(frame) in bp.TO_BOARD.values() else bp.FROM_BOARD
    assert bp.decode(text, accept) == frame


def test_each_side_refuses_the_other_sides_sentences():
    with pytest.raises(bp.BadFrame) as e:
        bp.decode("$PMRVC,7,1713,1689*43", bp.FROM_BOARD)  # our own command echoed back
    assert e.value.reason == bp.Reason.UNSUPPORTED
    with pytest.raises(bp.BadFrame) as e:
        bp.decode("$PMRVK,7,1713,1689,A*26", bp.TO_BOARD)
    assert e.value.reason == bp.Reason.UNSUPPORTED


def _framed(payload: str) -> bytes:
    return f"${payload}*{xor(payload.encode()):02X}\r\n".encode("latin-1")


FAULTS = [
    (b"$PMRVJ,1,-250,600*63\r\n", "bad_checksum"),
    (b"$PMRVJ,1,-250,600\r\n", "no_checksum"),
    (b"$PMRVJ,1,-250,600*XX\r\n", "no_checksum"),
    (b"$PMRVJ,1,-250,600*6\r\n", "malformed"),
    (b"$PMRVJ,1,-250,600*G2\r\n", "malformed"),
    (_framed("PMRVJ,1,-2\x0150,600"), "malformed"),
    (_framed("GPGGA,1,2,3"), "unsupported"),
    (_framed("PMRVX,1,2"), "unsupported"),
    (_framed("PMRVC,1,1500,1500"), "unsupported"),
    (_framed("PMRVJ,1,-250"), "bad_field"),
    (_framed("PMRVJ,2,-250,600"), "bad_field"),
    (_framed("PMRVJ,1,-2.5,600"), "bad_field"),
    (_framed("PMRVK,7,1713,1689,Q"), "bad_field"),
    (_framed("PMRVB,abc,,,"), "bad_field"),
    (_framed("PMRVJ,1,-250,1001"), "out_of_range"),
    (_framed("PMRVK,7,2500,1689,A"), "out_of_range"),
    (_framed("PMRVB,nan,,,"), "out_of_range"),
    (_framed("PMRVR,0,1500,1500,1800,1500,9999,1500,1500,1500"), "out_of_range"),
    (_framed("PMRVB," + "1" * 90 + ",,,"), "too_long"),
]


def make_link(**kw) -> board.BoardLink:
    return board.make_link(board.MotorBoardConfig(**kw))


@pytest.mark.parametrize("wire,reason", FAULTS)
def test_every_framing_fault_is_refused_and_counted_under_its_reason(wire, reason):
    link = make_link()
    assert link.feed(wire, 1.0) == []
    counts = {r.value: n for r, n in link.rejected.items()}
    assert counts[reason] == 1, (wire, counts)
    assert sum(counts.values()) == 1
    assert link.last_rx_t is None  # a refused frame does not keep the link alive
    st_ = link.status(1.0, True)
    assert st_.values[f"rejected_{reason}"] == 1


def test_junk_between_frames_is_counted_and_frames_still_read():
    link = make_link()
    out = link.feed(b"\x00\xff\xfegarbage$$" + GOLDEN_FROM_BOARD[4][0] + b"noise\r\n", 1.0)
    assert [type(o) for o in out] == [board.Wrench]
    assert link.assembler.junk_bytes > 0


def _valid_stream() -> bytes:
    return b"".join(w for w, _ in GOLDEN_FROM_BOARD)


def _pwm_out(link: board.BoardLink, t: float) -> tuple[int, int]:
    frames = [f for f in link.tick(t) if f.startswith(b"$PMRVC")]
    cmd = bp.decode(frames[-1].decode().strip(), bp.TO_BOARD)
    return cmd.pwm_port, cmd.pwm_stbd


@FUZZ
@given(st.lists(st.binary(max_size=120), max_size=30))
def test_fuzz_any_bytes_no_exception_and_no_motion(chunks):
    link = make_link()
    link.thrust(0, 40.0, 0.0)
    link.thrust(1, -20.0, 0.0)
    before = link.sent_pwm
    outputs = []
    for i, c in enumerate(chunks):
        outputs += link.feed(c, 0.01 * i)
    # random bytes never form a checksum-valid board frame here; whatever came in,
    # nothing was made of it and the pulses the IPC sends are the mixer's alone
    assert [o for o in outputs if isinstance(o, board.Wrench | board.BatteryReading)] == []
    assert _pwm_out(link, 0.2) == before
    assert link.status(0.3, True).level in (OK, WARN, ERROR)


@FUZZ
@given(st.data())
def test_fuzz_one_character_changed_never_commands(data):
    wire, frame = data.draw(st.sampled_from(GOLDEN_FROM_BOARD))
    text = wire.rstrip(b"\r\n")
    i = data.draw(st.integers(1, len(text) - 1))
    c = data.draw(st.integers(0, 255).filter(lambda b: b != text[i]))
    bad = text[:i] + bytes([c]) + text[i + 1 :] + b"\r\n"
    link = make_link()
    out = link.feed(bad, 1.0)
    assert not [o for o in out if isinstance(o, board.Wrench | board.BatteryReading)]
    assert link.rejected and sum(link.rejected.values()) + link.assembler.junk_bytes >= 1


@FUZZ
@given(st.lists(st.tuples(st.binary(max_size=40), st.integers(1, 7)), min_size=1, max_size=8))
def test_fuzz_valid_frames_in_garbage_are_all_read(parts):
    stream = b""
    for junk, k in parts:
        junk = junk.replace(b"$", b"").replace(b"!", b"")
        stream += junk + b"\r\n" + GOLDEN_FROM_BOARD[k][0]
    link = make_link()
    n = 0
    for i in range(0, len(stream), 7):  # any chunking
        link.feed(stream[i : i + 7], 1.0)
    n = sum(link.good.values())
    assert n == len(parts)


# ---------------------------------------------------------------------- calibration
def curve(reverse=False, min_thrust=0.5) -> ThrusterCurve:
    return ThrusterCurve(load_calibration(default_calibration_path()), reverse, min_thrust)


def test_default_calibration_is_labelled_a_default():
    cal = load_calibration(default_calibration_path())
    assert cal.measured is False and "default" in cal.name.lower()
    assert "NOT A MEASUREMENT" in default_calibration_path().read_text()


def test_thrust_to_pwm_skips_the_dead_band_saturates_and_round_trips():
    c = curve()
    assert c.pwm(0.0) == c.pwm(0.3) == c.pwm(-0.3) == c.pwm(math.nan) == 1500
    assert c.pwm(0.6) > 1525 and c.pwm(-0.6) < 1475  # just outside the dead band
    assert c.pwm(1e6) == 1900 and c.pwm(-1e6) == 1100
    for thrust in (1.0, 5.0, 20.0, 60.0, 100.0, 149.0, -1.0, -10.0, -40.0, -75.0):
        p = c.pwm(thrust)
        back = c.thrust(p)
        slope = abs(c.thrust(p + 1) - c.thrust(p - 1)) / 2.0
        assert abs(back - thrust) <= 0.5 * slope + 1e-6, (thrust, p, back)
    ps = [c.pwm(t) for t in range(1, 150)]
    assert ps == sorted(ps)


def test_reverse_mirrors_the_pulse_and_keeps_the_thrust():
    c, r = curve(), curve(reverse=True)
    for thrust in (10.0, 60.0, -30.0):
        assert r.pwm(thrust) == 3000 - c.pwm(thrust)
        assert r.thrust(r.pwm(thrust)) == pytest.approx(c.thrust(c.pwm(thrust)))


def test_bad_calibrations_are_refused(tmp_path):
    bad = [
        "points: [[1100, -10], [1500, 0], [1400, 5], [1900, 10]]",
        "points: [[1100, 10], [1500, 0], [1600, 5], [1900, 10]]",
        "points: [[1100, -10], [1500, 2], [1900, 10]]",
        "points: [[1100, -10], [1450, 0], [1550, 0], [1900, .nan]]",
        "points: nope",
    ]
    for i, text in enumerate(bad):
        p = tmp_path / f"bad{i}.yaml"
        p.write_text(text)
        with pytest.raises(ValueError):
            load_calibration(p)
    with pytest.raises(ValueError):
        ThrusterCurve(Calibration("x", False, 1500, ((1100, -1.0), (1900, 1.0))))


# ---------------------------------------------------------------------- the link
def decode_sent(frames) -> list:
    return [bp.decode(f.decode().strip(), bp.TO_BOARD) for f in frames if f]


def test_a_pair_of_mixer_commands_makes_one_frame_with_the_next_sequence_number():
    link = make_link()
    c = link.curves[0]
    assert link.thrust(0, 60.0, 1.0) is None  # waits for its starboard partner
    f = decode_sent([link.thrust(1, -20.0, 1.0)])[0]
    assert f == bp.Command(0, c.pwm(60.0), c.pwm(-20.0))
    link.thrust(0, 60.0, 1.05)
    assert decode_sent([link.thrust(1, 60.0, 1.05)])[0].seq == 1
    link.seq = bp.SEQ_MOD - 1
    link.thrust(0, 1.0, 1.1)
    assert decode_sent([link.thrust(1, 1.0, 1.1)])[0].seq == bp.SEQ_MOD - 1
    assert link.seq == 0  # wraps


def test_quiet_mixer_is_repeated_and_a_dead_mixer_sent_neutral():
    link = make_link()
    link.thrust(0, 60.0, 1.0)
    link.thrust(1, 60.0, 1.0)
    p = link.curves[0].pwm(60.0)
    assert link.tick(1.01) == []  # sent 10 ms ago: nothing due
    assert decode_sent(link.tick(1.06))[0][1:] == (p, p)  # repeat while fresh
    assert decode_sent(link.tick(1.4))[0][1:] == (p, p)
    assert decode_sent(link.tick(1.6))[0][1:] == (1500, 1500)  # 0.6 s old: mixer gone
    assert link.neutral_sent == 1
    link.thrust(0, math.inf, 2.0)
    f = decode_sent([link.thrust(1, 60.0, 2.0)])[0]
    assert f.pwm_port == 1500 and f.pwm_stbd == p and link.bad_thrust == 1


def feed(link, *frames, t=1.0):
    return link.feed(b"".join(bp.encode(f) for f in frames), t)


def test_arms_a_disarmed_board_but_never_resets_an_estop_by_itself():
    link = make_link()
    feed(link, bp.BoardStatus("D", "N", 500, 0), t=1.0)
    arm = [f for f in decode_sent(link.tick(1.0)) if isinstance(f, bp.ModeCommand)]
    assert [a.command for a in arm] == ["ARM"]
    assert not [f for f in decode_sent(link.tick(1.2)) if isinstance(f, bp.ModeCommand)]
    out = feed(link, bp.BoardStatus("E", "P", 500, 0), t=2.0)
    assert board.EstopState(True, "E", "P") in out
    for t in (2.0, 3.0, 4.0):
        assert not [f for f in decode_sent(link.tick(t)) if isinstance(f, bp.ModeCommand)]
    assert link.status(4.0, True).level == ERROR
    ok, reason, frame = link.request("reset", 4.0)
    assert not ok and frame is None and "pressed" in reason
    feed(link, bp.BoardStatus("E", "L", 500, 0), t=4.1)
    ok, _, frame = link.request("reset", 4.1)
    assert ok and decode_sent([frame])[0].command == "RESET"
    out = feed(link, bp.BoardStatus("D", "N", 500, 0), t=4.2)
    assert board.EstopState(False, "D", "N") in out
    assert [f.command for f in decode_sent(link.tick(4.7)) if isinstance(f, bp.ModeCommand)] == [
        "ARM"
    ]
    ok, _, frame = link.request("disarm", 5.0)
    assert ok and decode_sent([frame])[0].command == "DISARM"
    assert not [f for f in decode_sent(link.tick(6.0)) if isinstance(f, bp.ModeCommand)]
    assert link.request("launch", 6.0)[0] is False


def test_rc_and_joystick_publish_only_while_their_switch_is_on():
    link = make_link()
    ch = [1500] * 8
    ch[2], ch[0], ch[4] = 2000, 1750, 1100  # full throttle, half right, switch off
    assert feed(link, bp.Rc(False, tuple(ch))) == []
    ch[4] = 1900
    (w,) = feed(link, bp.Rc(False, tuple(ch)))
    assert w.source == "rc" and w.tau_u == pytest.approx(200.0)
    assert w.tau_r < 0  # to starboard = clockwise = negative in ENU
    assert feed(link, bp.Rc(True, tuple(ch))) == []  # receiver failsafe
    assert link.counts["rc_failsafe"] == 1
    assert feed(link, bp.Joystick(False, 0, 1000)) == []
    (w,) = feed(link, bp.Joystick(True, -1000, -1000))
    assert w == board.Wrench("manual", -100.0, 60.0)
    (w,) = feed(link, bp.Joystick(True, 30, -40))  # inside the dead zone
    assert w == board.Wrench("manual", 0.0, 0.0)


def test_battery_ack_and_latency():
    link = make_link()
    link.thrust(0, 10.0, 1.0)
    link.thrust(1, 10.0, 1.0)
    out = feed(link, bp.Ack(0, 1540, 1540, "A"), bp.Battery(52.0, 10.0, 100.0, 80.0), t=1.02)
    ack = next(o for o in out if isinstance(o, board.AppliedPwm))
    assert ack.latency == pytest.approx(0.02)
    assert board.BatteryReading(bp.Battery(52.0, 10.0, 100.0, 80.0)) in out


def test_diagnostics_levels_link_lost_port_closed_disarmed_ok():
    link = make_link()
    assert link.status(0.0, False).level == ERROR
    link.tick(0.0)
    assert link.status(0.1, True).level == WARN  # waiting
    assert link.status(2.0, True).level == ERROR  # never heard: silent
    feed(link, bp.BoardStatus("A", "N", 500, 0), t=2.0)
    assert link.status(2.1, True).level == OK
    assert link.status(2.5, True).level == WARN  # stale
    s = link.status(3.5, True)
    assert s.level == ERROR and "silent" in s.message and s.values["link"] == "down"
    feed(link, bp.BoardStatus("D", "N", 500, 0), t=4.0)
    assert link.status(4.0, True).level == WARN
    v = link.status(4.0, True).values
    assert "DEFAULT" in v["calibration_port"] and v["command_age_port_s"] == "never"
