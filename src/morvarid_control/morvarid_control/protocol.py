"""The shore link's wire protocol ``morvarid.shore/1``: newline-delimited JSON over TCP.

Design notes: ``docs/design/control.md``, section ``morvarid_control.protocol``.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import math
import os
import secrets
import stat
from dataclasses import dataclass
from pathlib import Path

SCHEMA = "morvarid.shore/1"
AUTH_METHOD = "hmac-sha256"
MIN_SECRET_BYTES = 16
ENV_SECRET = "MORVARID_SHORE_SECRET"
COMMANDS = (
    "mission",
    "preview",
    "start",
    "pause",
    "resume",
    "abort",
    "set_mode",
    "gui_thrust",
    "get_path",
    "ping",
)
ARBITER_COMMANDS = ("start", "pause", "resume", "abort", "set_mode")
SET_MODES = ("auto", "gui", "hold", "stop", "return")
TURN_STYLES = ("auto", "arc", "bulb")
MISSION_OPTIONAL = ("start", "name", "line_direction", "turn_style", "lead_in", "lead_out")


class ProtocolError(ValueError):
    """A message that breaks the protocol; ``kind`` names the diagnostics counter."""

    def __init__(self, reason: str, kind: str = "malformed"):
        super().__init__(reason)
        self.reason = reason
        self.kind = kind


# ---------------------------------------------------------------------------- framing
def encode(msg: dict) -> bytes:
    """One message as a compact JSON line (UTF-8, ``\\n``); NaN/inf are not allowed."""
    return (json.dumps(msg, separators=(",", ":"), allow_nan=False) + "\n").encode()


def decode(line: bytes | str) -> dict:
    """Parse one line into a message object, or raise ProtocolError with the reason."""
    if isinstance(line, bytes | bytearray):
        try:
            line = bytes(line).decode("utf-8")
        except UnicodeDecodeError:
            raise ProtocolError("line is not UTF-8") from None
    line = line.strip()
    if not line:
        raise ProtocolError("empty line")
    try:
        msg = json.loads(line)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, huge ints, deep nesting
        text = str(exc) if not isinstance(exc, RecursionError) else "nested too deeply"
        raise ProtocolError(f"malformed JSON: {text[:80]}") from None
    if not isinstance(msg, dict):
        raise ProtocolError("a message must be a JSON object")
    if not isinstance(msg.get("type"), str):
        raise ProtocolError("a message needs a string 'type'", "bad_type")
    return msg


def check_schema(msg: dict) -> None:
    if msg.get("schema") != SCHEMA:
        raise ProtocolError(f"'schema' must be {SCHEMA!r}", "bad_schema")


def finite_or_none(x):
    """A float for JSON: None when missing or not finite."""
    if x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _round(x, nd):
    v = finite_or_none(x)
    return None if v is None else round(v, nd)


# ---------------------------------------------------------------------------- secret
def load_secret(secret_file: str = "", environ=None) -> tuple[bytes | None, str]:
    """The shared secret and a sentence saying where it came from or why there is none.

    The file named by ``secret_file`` (whitespace at both ends stripped) is used when
    the parameter is set, else the ``MORVARID_SHORE_SECRET`` environment variable. A
    secret shorter than 16 bytes is refused. A group- or world-readable file is used but
    the sentence warns about it.
    """
    environ = os.environ if environ is None else environ
    if secret_file:
        path = Path(secret_file).expanduser()
        try:
            raw = path.read_bytes().strip()
            mode = path.stat().st_mode
        except OSError as exc:
            return None, f"cannot read secret_file {str(path)!r}: {exc.strerror or exc}"
        source = f"secret_file {str(path)!r}"
        if mode & (stat.S_IRGRP | stat.S_IROTH):
            source += " (warning: readable by group/others; chmod 600 it)"
    elif environ.get(ENV_SECRET):
        raw = environ[ENV_SECRET].strip().encode()
        source = f"environment variable {ENV_SECRET}"
    else:
        return None, (
            f"no shared secret: neither the {ENV_SECRET} environment variable nor the "
            "secret_file parameter is set, so every command is refused"
        )
    if len(raw) < MIN_SECRET_BYTES:
        return None, (
            f"the secret from {source} is {len(raw)} bytes, shorter than "
            f"{MIN_SECRET_BYTES}: every command is refused"
        )
    return raw, f"shared secret from {source}"


# ---------------------------------------------------------------------------- auth
def _mac(key: bytes, text: str | bytes) -> str:
    if isinstance(text, str):
        text = text.encode()
    return hmac.new(key, text, hashlib.sha256).hexdigest()


def client_mac(secret: bytes, nonce: str, cnonce: str) -> str:
    return _mac(secret, f"{SCHEMA} client {nonce} {cnonce}")


def server_mac(secret: bytes, nonce: str, cnonce: str) -> str:
    return _mac(secret, f"{SCHEMA} server {nonce} {cnonce}")


def session_key(secret: bytes, nonce: str, cnonce: str) -> bytes:
    return hmac.new(secret, f"{SCHEMA} session {nonce} {cnonce}".encode(), hashlib.sha256).digest()


def new_nonce(nbytes: int = 32) -> str:
    return secrets.token_hex(nbytes)


def _is_hex(s, lo: int, hi: int) -> bool:
    if not isinstance(s, str) or not lo <= len(s) <= hi:
        return False
    try:
        bytes.fromhex(s)
    except ValueError:
        return False
    return True


def hello_message(
    nonce: str, commands_enabled: bool, read_only: bool, reason: str, observers: bool = False
) -> dict:
    return {
        "schema": SCHEMA,
        "type": "hello",
        "server": "morvarid shore_link",
        "auth": AUTH_METHOD,
        "nonce": nonce,
        "commands_enabled": commands_enabled,
        "telemetry_without_auth": read_only,
        "observers": observers,
        "reason": reason,
    }


def observe_message() -> dict:
    """The client's request to watch read-only (telemetry, path, events; no commands)."""
    return {"schema": SCHEMA, "type": "observe"}


def observe_ok(max_observers: int, authenticated: bool) -> dict:
    return {
        "schema": SCHEMA,
        "type": "observe_ok",
        "max_observers": max_observers,
        "authenticated": authenticated,
        "reason": "read-only: telemetry, path and events; commands need authentication",
    }


class ServerSession:
    """The server's view of one connection's authentication and command stream."""

    def __init__(self, secret: bytes | None, nonce: str | None = None):
        self.secret = secret
        self.nonce = nonce or new_nonce()
        self.key: bytes | None = None
        self.last_seq: int | None = None

    @property
    def authenticated(self) -> bool:
        return self.key is not None

    def authenticate(self, msg: dict) -> dict:
        """Check an ``auth`` message; return ``auth_ok`` or raise ProtocolError."""
        check_schema(msg)
        if self.secret is None:
            raise ProtocolError("the boat has no shared secret configured", "auth_failed")
        if self.key is not None:
            raise ProtocolError("already authenticated", "bad_args")
        cnonce, mac = msg.get("cnonce"), msg.get("mac")
        if not _is_hex(cnonce, 32, 128):
            raise ProtocolError("'cnonce' must be 32-128 hex characters", "auth_failed")
        if not _is_hex(mac, 64, 64):
            raise ProtocolError("'mac' must be 64 hex characters", "auth_failed")
        expect = client_mac(self.secret, self.nonce, cnonce)
        if not hmac.compare_digest(expect.encode(), mac.lower().encode()):
            raise ProtocolError("authentication failed", "auth_failed")
        self.key = session_key(self.secret, self.nonce, cnonce)
        return {
            "schema": SCHEMA,
            "type": "auth_ok",
            "mac": server_mac(self.secret, self.nonce, cnonce),
        }

    def open_command(self, msg: dict) -> dict:
        """Verify a signed ``cmd`` message and return its body (ProtocolError if bad)."""
        check_schema(msg)
        if self.key is None:
            raise ProtocolError("not authenticated: send 'auth' first", "unauthenticated")
        body, mac = msg.get("body"), msg.get("mac")
        if not isinstance(body, str) or not isinstance(mac, str):
            raise ProtocolError("'cmd' needs a string 'body' and a string 'mac'", "bad_args")
        expect = _mac(self.key, body)
        if not hmac.compare_digest(expect.encode(), mac.lower().encode()):
            raise ProtocolError("bad signature", "bad_mac")
        try:
            cmd = json.loads(body)
        except (ValueError, RecursionError):
            raise ProtocolError("the signed body is not JSON", "malformed") from None
        if not isinstance(cmd, dict):
            raise ProtocolError("the signed body must be a JSON object", "malformed")
        seq = cmd.get("seq")
        if not isinstance(seq, int) or isinstance(seq, bool) or seq < 0:
            raise ProtocolError("the body needs an integer 'seq' >= 0", "bad_args")
        if self.last_seq is not None and seq <= self.last_seq:
            raise ProtocolError(
                f"seq {seq} is not above the last one ({self.last_seq}): replay refused", "replay"
            )
        self.last_seq = seq
        return cmd


class ClientSession:
    """The office side: answer the challenge, check the boat's proof, sign commands."""

    def __init__(self, secret: bytes):
        self.secret = secret
        self.cnonce = new_nonce(32)
        self.nonce: str | None = None
        self.key: bytes | None = None
        self.seq = 0

    def auth_message(self, hello: dict) -> dict:
        nonce = hello.get("nonce")
        if not _is_hex(nonce, 32, 128):
            raise ProtocolError("the server's hello has no valid nonce")
        self.nonce = nonce
        return {
            "schema": SCHEMA,
            "type": "auth",
            "cnonce": self.cnonce,
            "mac": client_mac(self.secret, nonce, self.cnonce),
        }

    def accept(self, auth_ok: dict) -> None:
        """Check the server's proof (it knows the secret) and derive the session key."""
        if self.nonce is None:
            raise ProtocolError("no hello yet")
        expect = server_mac(self.secret, self.nonce, self.cnonce)
        mac = auth_ok.get("mac")
        if not isinstance(mac, str) or not hmac.compare_digest(expect.encode(), mac.encode()):
            raise ProtocolError("the server could not prove it knows the secret")
        self.key = session_key(self.secret, self.nonce, self.cnonce)

    def command(self, cmd: str, **args) -> dict:
        """A signed ``cmd`` message; ``id`` defaults to the sequence number."""
        if self.key is None:
            raise ProtocolError("not authenticated")
        self.seq += 1
        body = {"cmd": cmd, "seq": self.seq, **args}
        body.setdefault("id", self.seq)
        text = json.dumps(body, separators=(",", ":"), allow_nan=False)
        return {"schema": SCHEMA, "type": "cmd", "body": text, "mac": _mac(self.key, text)}


# ---------------------------------------------------------------------------- commands
@dataclass(frozen=True)
class CommandLimits:
    gui_max_thrust: float = 400.0  # N per thruster
    gui_max_surge: float = 800.0  # N
    gui_max_yaw: float = 500.0  # N m
    max_line_spacing: float = 1000.0
    max_point_spacing: float = 100.0
    max_speed: float = 3.0


def _number(cmd: dict, key: str, lo: float, hi: float, required: bool = True):
    v = cmd.get(key)
    if v is None and not required:
        return None
    if not isinstance(v, int | float) or isinstance(v, bool):
        raise ProtocolError(f"'{key}' must be a number", "bad_args")
    v = float(v)
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ProtocolError(f"'{key}' must be within [{lo:g}, {hi:g}], got {v:g}", "bad_args")
    return v


def _latlon(p, what: str) -> list[float]:
    if isinstance(p, dict):
        p = [p.get("lat"), p.get("lon")]
    if not isinstance(p, list | tuple) or len(p) != 2:
        raise ProtocolError(f"{what} must be [lat, lon] or {{'lat':, 'lon':}}", "bad_args")
    lat, lon = p
    for v in (lat, lon):
        if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
            raise ProtocolError(f"{what}: lat and lon must be finite numbers", "bad_args")
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise ProtocolError(f"{what}: lat must be in [-90, 90] and lon in [-180, 180]", "bad_args")
    return [float(lat), float(lon)]


def validate_command(cmd: dict, limits: CommandLimits | None = None) -> tuple[str, dict]:
    """(name, normalised arguments) of a command body, or ProtocolError with the reason."""
    limits = limits or CommandLimits()
    name = cmd.get("cmd")
    if not isinstance(name, str):
        raise ProtocolError("the body needs a string 'cmd'", "bad_args")
    if name not in COMMANDS:
        raise ProtocolError(
            f"unknown command {name[:40]!r}; known: {', '.join(COMMANDS)}", "unknown"
        )
    if name in ("mission", "preview"):  # preview: planned by the boat's planner, not run
        corners = cmd.get("corners")
        if not isinstance(corners, list) or len(corners) != 4:
            raise ProtocolError("'corners' must be a list of four [lat, lon] points", "bad_args")
        args = {
            "corners": [_latlon(c, f"corner {i + 1}") for i, c in enumerate(corners)],
            "line_spacing": _number(cmd, "line_spacing", 0.1, limits.max_line_spacing),
            "point_spacing": _number(cmd, "point_spacing", 0.05, limits.max_point_spacing),
            "speed": _number(cmd, "speed", 0.05, limits.max_speed),
        }
        if cmd.get("start") is not None:
            args["start"] = _latlon(cmd["start"], "start")
        direction = cmd.get("line_direction")
        if direction is not None:
            if direction != "longest_edge":
                direction = _number(cmd, "line_direction", -360.0, 360.0)
            args["line_direction"] = direction
        if cmd.get("turn_style") is not None:
            if cmd["turn_style"] not in TURN_STYLES:
                raise ProtocolError(
                    f"'turn_style' must be one of {', '.join(TURN_STYLES)}", "bad_args"
                )
            args["turn_style"] = cmd["turn_style"]
        for key in ("lead_in", "lead_out"):
            if cmd.get(key) is not None:
                args[key] = _number(cmd, key, 0.0, 1000.0)
        if cmd.get("name") is not None:
            if not isinstance(cmd["name"], str) or len(cmd["name"]) > 100:
                raise ProtocolError("'name' must be a string of at most 100 characters", "bad_args")
            args["name"] = cmd["name"]
        return name, args
    if name == "set_mode":
        mode = cmd.get("mode")
        if mode not in SET_MODES:
            raise ProtocolError(f"'mode' must be one of {', '.join(SET_MODES)}", "bad_args")
        return name, {"mode": mode}
    if name == "gui_thrust":
        has_pair = "port" in cmd or "stbd" in cmd
        has_wrench = "tau_u" in cmd or "tau_r" in cmd
        if has_pair == has_wrench:
            raise ProtocolError(
                "gui_thrust needs either 'port' and 'stbd' (N) or 'tau_u' (N) and 'tau_r' (N m)",
                "bad_args",
            )
        if has_pair:
            m = limits.gui_max_thrust
            return name, {"port": _number(cmd, "port", -m, m), "stbd": _number(cmd, "stbd", -m, m)}
        return name, {
            "tau_u": _number(cmd, "tau_u", -limits.gui_max_surge, limits.gui_max_surge),
            "tau_r": _number(cmd, "tau_r", -limits.gui_max_yaw, limits.gui_max_yaw),
        }
    return name, {}


def command_id(cmd) -> str | int | None:
    """The client's ``id`` for the ack, if it is a short string or an integer."""
    if not isinstance(cmd, dict):
        return None
    i = cmd.get("id")
    if isinstance(i, bool):
        return None
    if isinstance(i, int) or (isinstance(i, str) and len(i) <= 64):
        return i
    return None


def ack(cmd_id, cmd: str | None, ok: bool, reason: str, **extra) -> dict:
    msg = {"schema": SCHEMA, "type": "ack", "id": cmd_id, "cmd": cmd, "ok": ok, "reason": reason}
    msg.update(extra)
    return msg


def error(reason: str, **extra) -> dict:
    msg = {"schema": SCHEMA, "type": "error", "reason": reason}
    msg.update(extra)
    return msg


def mission_request(args: dict) -> dict:
    """The planner's ``mission/request`` JSON for a validated ``mission`` command.

    The planner's mission file format (``morvarid_guidance.mission``): ``frame:
    geodetic``, ``corners`` as [lat, lon], spacings, speed and the optional
    line_direction / turn_style / lead_in / lead_out; ``start`` and ``source`` travel as
    extra keys.
    """
    req = {
        "frame": "geodetic",
        "corners": [list(c) for c in args["corners"]],
        "line_spacing": args["line_spacing"],
        "point_spacing": args["point_spacing"],
        "speed": args["speed"],
        "source": "shore_link",
    }
    for key in MISSION_OPTIONAL:
        if key in args:
            req[key] = args[key]
    return req


# ---------------------------------------------------------------------------- telemetry
def telemetry_message(
    seq: int,
    t: float,
    *,
    lat=None,
    lon=None,
    fix=None,
    heading_deg=None,
    yaw=None,
    speed=None,
    depth_port=None,
    depth_center=None,
    depth_stbd=None,
    water_temp=None,
    battery_voltage=None,
    battery_fraction=None,
    obstacles=(),
    path_id=None,
    target=None,
    mode=None,
    failsafes=(),
    cte=None,
    line=None,
    lines=None,
    state=None,
    fraction=None,
    east=None,
    north=None,
    time_left=None,
    simulated=False,
) -> dict:
    """One telemetry message (README "telemetry"); missing or stale values are null.

    ``simulated`` (the sim profile's shore link) labels the data: ``"simulated": true``
    and ``"source": "simulation"``, else ``false`` and ``"boat"``.
    """

    def _int(x):
        return x if isinstance(x, int) and not isinstance(x, bool) else None

    return {
        "schema": SCHEMA,
        "type": "telemetry",
        "seq": int(seq),
        "t": _round(t, 3),
        "lat": _round(lat, 8),
        "lon": _round(lon, 8),
        "fix": fix,
        "heading": _round(heading_deg, 2),
        "yaw": _round(yaw, 4),
        "speed": _round(speed, 3),
        "east": _round(east, 2),
        "north": _round(north, 2),
        "depth": {
            "port": _round(depth_port, 3),
            "center": _round(depth_center, 3),
            "stbd": _round(depth_stbd, 3),
        },
        "water_temp": _round(water_temp, 2),
        "battery_voltage": _round(battery_voltage, 2),
        "battery_fraction": _round(battery_fraction, 3),
        "obstacles": list(obstacles),
        "path_id": path_id,
        "target": target,
        "mode": mode,
        "failsafes": list(failsafes),
        "cte": _round(cte, 3),
        "line": _int(line),
        "lines": _int(lines),
        "state": state if isinstance(state, str) else None,
        "fraction": _round(fraction, 4),
        "time_left": _round(time_left, 1),
        "simulated": bool(simulated),
        "source": "simulation" if simulated else "boat",
    }


def yaw_to_heading_deg(yaw: float) -> float:
    """ENU yaw (rad, 0 = East, CCW) -> compass heading (deg, 0 = North, clockwise)."""
    return (90.0 - math.degrees(yaw)) % 360.0


def enu_to_latlon(points, datum: dict):
    """[[e, n], ...] in the plan's datum -> [[lat, lon], ...] (pymap3d, WGS84)."""
    import numpy as np
    from morvarid_common import geodesy

    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return []
    origin = (float(datum["lat"]), float(datum["lon"]), float(datum.get("alt", 0.0)))
    lat, lon, _ = geodesy.enu_to_geodetic(pts[:, 0], pts[:, 1], np.zeros(len(pts)), origin)
    return [[round(float(a), 8), round(float(b), 8)] for a, b in zip(lat, lon, strict=True)]


MAX_OBSTACLES = 100  # tracked obstacles per telemetry message (the nearest first)


def obstacle_items(tracks, datum: dict, boat=None) -> list[dict]:
    """Telemetry's ``obstacles``: each track (``morvarid_common.obstacles.Track`` in map) as
    ``{id, lat, lon, east, north, radius, vx, vy, age}``, at most ``MAX_OBSTACLES``, the
    nearest to ``boat`` (east, north) first when it is given."""
    tracks = [t for t in tracks if all(map(math.isfinite, (t.x, t.y, t.radius)))]
    if boat is not None:
        tracks.sort(key=lambda t: math.hypot(t.x - boat[0], t.y - boat[1]) - t.radius)
    tracks = tracks[:MAX_OBSTACLES]
    ll = enu_to_latlon([(t.x, t.y) for t in tracks], datum)
    return [
        {
            "id": int(t.id),
            "lat": p[0],
            "lon": p[1],
            "east": _round(t.x, 2),
            "north": _round(t.y, 2),
            "radius": _round(t.radius, 2),
            "vx": _round(t.vx, 2),
            "vy": _round(t.vy, 2),
            "age": _round(t.age, 1),
        }  # fmt: skip
        for t, p in zip(tracks, ll, strict=True)
    ]


def path_message(plan: dict, path_id: int, max_points: int = 2000) -> dict:
    """The ``path`` message for a ``morvarid.plan/1`` plan: lines and points in lat/lon.

    ``points`` is decimated (every k-th point, the last kept) to at most ``max_points``;
    ``decimation`` says by how much. Raises ValueError for a plan without datum/points.
    """
    datum = plan["datum"]
    pts = plan.get("points") or []
    step = max(1, math.ceil(len(pts) / max(1, max_points)))
    sel = list(pts[::step])
    if pts and (len(pts) - 1) % step:
        sel.append(pts[-1])
    lines = []
    for ln in plan.get("lines") or []:
        ends = enu_to_latlon([ln["start"], ln["end"]], datum)
        lines.append(
            {
                "index": ln.get("index"),
                "start": ends[0],
                "end": ends[1],
                "direction": ln.get("direction"),
            }
        )
    return {
        "schema": SCHEMA,
        "type": "path",
        "path_id": int(path_id),
        "datum": {k: datum.get(k) for k in ("lat", "lon", "alt")},
        "speed": finite_or_none(plan.get("speed")),
        "line_spacing": finite_or_none(plan.get("line_spacing")),
        "point_spacing": finite_or_none(plan.get("point_spacing")),
        "lines": lines,
        "points": enu_to_latlon(sel, datum),
        "n_points": len(pts),
        "decimation": step,
    }


def line_target(plan: dict, line: int | None) -> list[float] | None:
    """The end of survey line ``line`` (1-based, as guidance/progress counts) in lat/lon."""
    if not plan or not isinstance(line, int) or isinstance(line, bool):
        return None
    lines = plan.get("lines") or []
    if not 1 <= line <= len(lines):
        return None
    try:
        return enu_to_latlon([lines[line - 1]["end"]], plan["datum"])[0]
    except (KeyError, TypeError, ValueError):
        return None
