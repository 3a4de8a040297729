"""Shore link protocol morvarid.shore/1: framing, authentication, replay, validation."""

from __future__ import annotations

import json
import math
import os

import pymap3d
import pytest

from morvarid_control import protocol as P

SECRET = b"correct horse battery staple"


def handshake(secret_server=SECRET, secret_client=SECRET):
    srv = P.ServerSession(secret_server)
    hello = P.hello_message(srv.nonce, True, False, "")
    cli = P.ClientSession(secret_client)
    return srv, cli, cli.auth_message(hello)


def test_encode_decode_roundtrip_and_framing():
    msg = {"schema": P.SCHEMA, "type": "ping", "x": [1, 2.5, None]}
    line = P.encode(msg)
    assert line.endswith(b"\n") and line.count(b"\n") == 1
    assert P.decode(line) == msg
    with pytest.raises(ValueError):
        P.encode({"type": "x", "v": math.nan})  # never NaN on the wire


@pytest.mark.parametrize(
    "line, reason",
    [
        (b"{not json", "malformed JSON"),
        (b"[1, 2, 3]", "JSON object"),
        (b'{"no": "type"}', "'type'"),
        (b'{"type": 5}', "'type'"),
        (b"\xff\xfe{}", "UTF-8"),
        (b"[" * 5000 + b"]" * 5000, "malformed JSON"),
        (b'{"type": "x", "n": ' + b"9" * 5000 + b"}", "malformed JSON"),
        (b"   ", "empty"),
    ],
)
def test_malformed_lines_raise_protocol_errors(line, reason):
    with pytest.raises(P.ProtocolError, match=reason):
        P.decode(line)


def test_challenge_response_and_signed_commands():
    srv, cli, auth = handshake()
    ok = srv.authenticate(auth)
    assert ok["type"] == "auth_ok" and srv.authenticated
    cli.accept(ok)  # the boat proved it knows the secret too
    body = srv.open_command(cli.command("start"))
    assert body["cmd"] == "start" and body["seq"] == 1
    body = srv.open_command(cli.command("set_mode", mode="hold"))
    assert body["mode"] == "hold" and body["seq"] == 2


def test_wrong_secret_is_refused_and_server_proof_checked():
    srv, _, auth = handshake(secret_client=b"wrong secret, long enough")
    with pytest.raises(P.ProtocolError, match="authentication failed") as exc:
        srv.authenticate(auth)
    assert exc.value.kind == "auth_failed" and not srv.authenticated
    # a fake boat (wrong secret) cannot fake auth_ok either
    _, cli, _ = handshake()
    with pytest.raises(P.ProtocolError, match="prove"):
        cli.accept({"schema": P.SCHEMA, "type": "auth_ok", "mac": "0" * 64})
    assert cli.key is None


def test_replayed_auth_and_commands_are_refused():
    srv, cli, auth = handshake()
    cli.accept(srv.authenticate(auth))
    start = cli.command("start")
    srv.open_command(start)
    with pytest.raises(P.ProtocolError, match="replay") as exc:
        srv.open_command(start)  # the same signed command again
    assert exc.value.kind == "replay"
    # the captured auth message on a new connection (new nonce) fails
    srv2 = P.ServerSession(SECRET)
    with pytest.raises(P.ProtocolError, match="authentication failed"):
        srv2.authenticate(auth)
    # a command signed for the first session is not valid on another one
    srv3, cli3, auth3 = handshake()
    cli3.accept(srv3.authenticate(auth3))
    with pytest.raises(P.ProtocolError, match="bad signature"):
        srv3.open_command(cli.command("abort"))


def test_tampered_unsigned_and_unauthenticated_commands():
    srv, cli, auth = handshake()
    with pytest.raises(P.ProtocolError, match="not authenticated") as exc:
        srv.open_command({"schema": P.SCHEMA, "type": "cmd", "body": '{"seq": 1}', "mac": "00"})
    assert exc.value.kind == "unauthenticated"
    cli.accept(srv.authenticate(auth))
    msg = cli.command("set_mode", mode="hold")
    msg["body"] = msg["body"].replace("hold", "stop")
    with pytest.raises(P.ProtocolError, match="bad signature"):
        srv.open_command(msg)
    with pytest.raises(P.ProtocolError, match="string 'body'"):
        srv.open_command({"schema": P.SCHEMA, "type": "cmd", "body": {"cmd": "start"}, "mac": "x"})
    with pytest.raises(P.ProtocolError, match="schema"):
        srv.open_command({"type": "cmd", "body": "{}", "mac": "x"})


def test_no_secret_configured_refuses_authentication():
    srv = P.ServerSession(None)
    cli = P.ClientSession(SECRET)
    auth = cli.auth_message(P.hello_message(srv.nonce, False, False, "no secret"))
    with pytest.raises(P.ProtocolError, match="no shared secret"):
        srv.authenticate(auth)


def test_auth_message_shape_is_checked():
    srv = P.ServerSession(SECRET)
    for bad in (
        {"schema": P.SCHEMA, "type": "auth", "cnonce": "zz" * 20, "mac": "0" * 64},
        {"schema": P.SCHEMA, "type": "auth", "cnonce": "ab" * 20, "mac": "0" * 10},
        {"schema": P.SCHEMA, "type": "auth", "cnonce": "ab", "mac": "0" * 64},
    ):
        with pytest.raises(P.ProtocolError) as exc:
            srv.authenticate(bad)
        assert exc.value.kind == "auth_failed"


def test_load_secret_sources(tmp_path):
    f = tmp_path / "shore.secret"
    f.write_text("a-file-secret-of-enough-length\n")
    os.chmod(f, 0o600)
    secret, why = P.load_secret(str(f), environ={})
    assert secret == b"a-file-secret-of-enough-length" and "secret_file" in why
    assert "warning" not in why
    os.chmod(f, 0o644)
    assert "warning" in P.load_secret(str(f), environ={})[1]
    secret, why = P.load_secret("", environ={P.ENV_SECRET: "an-env-secret-0123456"})
    assert secret == b"an-env-secret-0123456" and P.ENV_SECRET in why
    # the file parameter wins over the environment
    assert P.load_secret(str(f), environ={P.ENV_SECRET: "x" * 20})[0] == (
        b"a-file-secret-of-enough-length"
    )
    secret, why = P.load_secret("", environ={})
    assert secret is None and "every command is refused" in why
    secret, why = P.load_secret("", environ={P.ENV_SECRET: "short"})
    assert secret is None and "shorter than 16" in why
    secret, why = P.load_secret(str(tmp_path / "missing"), environ={})
    assert secret is None and "cannot read" in why


MISSION = {
    "cmd": "mission",
    "corners": [
        [36.856451, 53.369],
        [36.856451, 53.370682],
        [36.856902, 53.370682],
        [36.856902, 53.369],
    ],
    "line_spacing": 25.0,
    "point_spacing": 1.0,
    "speed": 1.1,
}


def test_validate_commands():
    name, args = P.validate_command(MISSION)
    assert name == "mission" and len(args["corners"]) == 4 and args["speed"] == 1.1
    assert P.validate_command({"cmd": "gui_thrust", "port": 10, "stbd": -5}) == (
        "gui_thrust",
        {"port": 10.0, "stbd": -5.0},
    )
    assert P.validate_command({"cmd": "gui_thrust", "tau_u": 100, "tau_r": 3})[1]["tau_r"] == 3.0
    assert P.validate_command({"cmd": "set_mode", "mode": "hold"}) == ("set_mode", {"mode": "hold"})
    assert P.validate_command({"cmd": "abort"}) == ("abort", {})
    bad = [
        ({"cmd": "launch_missiles"}, "unknown", "unknown command"),
        ({"nocmd": 1}, "bad_args", "string 'cmd'"),
        ({**MISSION, "corners": MISSION["corners"][:3]}, "bad_args", "four"),
        ({**MISSION, "corners": [[91.0, 0.0]] * 4}, "bad_args", "lat must be"),
        ({**MISSION, "speed": "fast"}, "bad_args", "'speed' must be a number"),
        ({**MISSION, "speed": True}, "bad_args", "'speed' must be a number"),
        ({**MISSION, "line_spacing": -1}, "bad_args", "within"),
        ({**MISSION, "turn_style": "loop"}, "bad_args", "turn_style"),
        ({"cmd": "gui_thrust", "port": 10}, "bad_args", "'stbd' must be a number"),
        ({"cmd": "gui_thrust", "port": 1e6, "stbd": 0}, "bad_args", "within"),
        ({"cmd": "gui_thrust", "port": 1, "stbd": 1, "tau_u": 1}, "bad_args", "either"),
        ({"cmd": "set_mode", "mode": "manual"}, "bad_args", "'mode' must be one of"),
    ]
    for cmd, kind, reason in bad:
        with pytest.raises(P.ProtocolError, match=reason) as exc:
            P.validate_command(cmd)
        assert exc.value.kind == kind, cmd


def test_mission_request_is_the_planners_mission_format():
    from morvarid_guidance.mission import mission_from_dict

    _, args = P.validate_command({**MISSION, "name": "office", "lead_in": 5.0})
    req = P.mission_request(args)
    m = mission_from_dict(json.loads(json.dumps(req)))
    assert m.frame == "geodetic" and m.name == "office" and m.lead_in == 5.0
    assert m.corners[1] == pytest.approx((36.856451, 53.370682))
    assert m.line_spacing == 25.0 and m.speed == 1.1


def test_telemetry_message_nulls_non_finite_values_and_encodes():
    msg = P.telemetry_message(
        7,
        12.5,
        lat=36.8,
        lon=53.3,
        speed=math.nan,
        depth_port=math.inf,
        depth_center=4.2,
        line=2,
        lines=3,
    )
    assert msg["speed"] is None and msg["depth"]["port"] is None and msg["depth"]["center"] == 4.2
    assert msg["obstacles"] == [] and msg["line"] == 2 and msg["lines"] == 3
    assert P.decode(P.encode(msg))["seq"] == 7
    assert P.yaw_to_heading_deg(0.0) == pytest.approx(90.0)  # East
    assert P.yaw_to_heading_deg(math.pi / 2) == pytest.approx(0.0)  # North


def test_path_message_and_line_target_are_geodetic():
    datum = {"lat": 36.856451, "lon": 53.369, "alt": 0.0}
    pts = [[float(e), 0.0] for e in range(0, 151)] + [[150.0, float(n)] for n in range(1, 26)]
    plan = {
        "schema": "morvarid.plan/1",
        "datum": datum,
        "speed": 1.1,
        "line_spacing": 25.0,
        "point_spacing": 1.0,
        "points": pts,
        "lines": [
            {"index": 0, "start": [0.0, 0.0], "end": [150.0, 0.0], "direction": "W->E"},
            {"index": 1, "start": [150.0, 25.0], "end": [0.0, 25.0], "direction": "E->W"},
        ],
    }
    msg = P.path_message(plan, 3, max_points=50)
    assert msg["path_id"] == 3 and msg["n_points"] == len(pts)
    assert len(msg["points"]) <= 51 and msg["decimation"] == 4
    e, n, _ = pymap3d.geodetic2enu(*msg["points"][-1], 0.0, datum["lat"], datum["lon"], 0.0)
    assert (e, n) == pytest.approx((150.0, 25.0), abs=0.01)
    tgt = P.line_target(plan, 2)
    e, n, _ = pymap3d.geodetic2enu(*tgt, 0.0, datum["lat"], datum["lon"], 0.0)
    assert (e, n) == pytest.approx((0.0, 25.0), abs=0.01)
    assert P.line_target(plan, 3) is None and P.line_target(plan, None) is None
    with pytest.raises(KeyError):
        P.path_message({"points": []}, 1)
