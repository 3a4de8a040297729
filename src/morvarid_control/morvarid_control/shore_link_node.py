"""shore_link_node: the boat's end of the office TCP link (protocol ``morvarid.shore/1``).

The socket I/O runs in ``server.ShoreServer``'s own thread (``selectors``); this node
exchanges with it through thread-safe queues only: telemetry, acks and the path go
out, authenticated and validated commands come in and are drained by a timer. The
protocol is in ``protocol.py`` and the package README.

Design notes: ``docs/design/control.md``, section ``morvarid_control.shore_link_node``.
"""

from __future__ import annotations

import collections
import json
import math
import os
import secrets
from dataclasses import dataclass

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from morvarid_common import contract
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.msgs import odometry_state
from morvarid_common.obstacles import unpack_tracks
from morvarid_common.qos import LATCHED
from morvarid_common.runner import run_node
from morvarid_common.timeutil import fill_stamp
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import (
    qos_profile_sensor_data,
)
from sensor_msgs.msg import BatteryState, NavSatFix, PointCloud2, Range, Temperature
from std_msgs.msg import Float64, String

from . import protocol as P
from .server import ServerLimits, ShoreServer
from .shore_info import write_info
from .shore_state import Requests, Telemetry


@dataclass(frozen=True)
class ShoreLinkConfig:
    address: str = param("127.0.0.1", "address to listen on (0.0.0.0 for the radio link)")
    port: int = param(7788, "TCP port")
    secret_file: str = param("", "file holding the shared secret (else $MORVARID_SHORE_SECRET)")
    generate_secret: bool = param(
        False, "with neither secret_file nor the variable: a random secret for this run (sim)"
    )
    info_file: str = param("", "write address, port (and a generated secret) here ('' = off)")
    max_observers: int = param(4, "read-only observers (telemetry, no commands) at most; 0 = none")
    telemetry_without_auth: bool = param(False, "send telemetry to unauthenticated clients")
    telemetry_rate: float = param(10.0, "Hz of telemetry (the paper's 10 Hz)")
    max_clients: int = param(16, "connections at most")
    max_pending: int = param(8, "unauthenticated connections at most (oldest evicted)")
    max_line_bytes: int = param(16384, "longest message line, bytes")
    max_output_bytes: int = param(262144, "per-client output backlog before it is dropped")
    telemetry_skip_bytes: int = param(65536, "per-client backlog above which telemetry is skipped")
    message_rate: float = param(20.0, "messages/s per client (token bucket)")
    message_burst: float = param(40.0, "token bucket depth, messages")
    auth_timeout: float = param(10.0, "s for a client to authenticate (unless read-only allowed)")
    max_inbound: int = param(256, "commands queued for the ROS side at most")
    stale_after: float = param(2.0, "s after which a telemetry value is sent as null")
    request_timeout: float = param(3.0, "s to wait for the mode arbiter's answer")
    mission_timeout: float = param(10.0, "s to wait for the planner's answer")
    gui_max_thrust: float = param(400.0, "N: largest gui_thrust per thruster")
    gui_max_surge: float = param(800.0, "N: largest gui_thrust tau_u")
    gui_max_yaw: float = param(500.0, "N m: largest gui_thrust tau_r")
    max_path_points: int = param(2000, "points of the path message at most (decimated)")
    max_rss_mb: float = param(400.0, "MB: resident memory above which diagnostics warn")
    simulated: bool = param(
        False, "the graph is simulated (sim profile): telemetry says so, the console shows it"
    )

    def validate(self) -> None:
        if not 0 <= self.port <= 65535:
            raise ValueError(f"port must be 0..65535, got {self.port}")
        for name in (
            "telemetry_rate",
            "stale_after",
            "request_timeout",
            "mission_timeout",
            "gui_max_thrust",
            "gui_max_surge",
            "gui_max_yaw",
            "max_rss_mb",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        if self.max_path_points < 2:
            raise ValueError("max_path_points must be >= 2")
        self.limits().validate()

    def limits(self) -> ServerLimits:
        return ServerLimits(
            max_clients=self.max_clients,
            max_pending=self.max_pending,
            max_line_bytes=self.max_line_bytes,
            max_output_bytes=self.max_output_bytes,
            telemetry_skip_bytes=self.telemetry_skip_bytes,
            message_rate=self.message_rate,
            message_burst=self.message_burst,
            auth_timeout=self.auth_timeout,
            max_inbound=self.max_inbound,
            telemetry_without_auth=self.telemetry_without_auth,
            max_observers=self.max_observers,
        )


def rss_bytes() -> int:
    """Resident set size of this process (Linux /proc; 0 where unavailable)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


class ShoreLinkNode(Node):
    def __init__(self, **kwargs):
        super().__init__("shore_link", **kwargs)
        self.cfg = declare_config(self, ShoreLinkConfig)
        cfg = self.cfg
        self.secret, self.secret_reason = P.load_secret(cfg.secret_file)
        generated = False
        if self.secret is None and cfg.generate_secret and not self._secret_configured():
            self.secret = secrets.token_hex(32).encode()
            self.secret_reason = f"a secret generated for this run (in {cfg.info_file or 'memory'})"
            generated = True
        if self.secret is None:
            self.get_logger().error(f"shore link: {self.secret_reason}")
        else:
            self.get_logger().info(f"shore link: commands enabled, {self.secret_reason}")
        self._logs: collections.deque = collections.deque(maxlen=200)
        self._log_dropped = 0
        self.server = ShoreServer(
            cfg.limits(),
            self.secret,
            self.secret_reason,
            P.CommandLimits(
                gui_max_thrust=cfg.gui_max_thrust,
                gui_max_surge=cfg.gui_max_surge,
                gui_max_yaw=cfg.gui_max_yaw,
            ),
            log=self._log_from_io,
        )
        self.counters = collections.Counter()
        self.tel = Telemetry(cfg.stale_after)
        self.requests = Requests(cfg.request_timeout, cfg.mission_timeout)
        self._seq = 0
        self._gui_client = None

        self.pub_gui = self.create_publisher(WrenchStamped, contract.CMD["gui"], 10)
        self.pub_gui_thrust = self.create_publisher(Vector3Stamped, contract.CMD_GUI_THRUST, 10)
        self.pub_request = self.create_publisher(String, contract.CONTROL_REQUEST, 20)
        self.pub_mission = self.create_publisher(String, contract.MISSION_REQUEST, 5)
        sd = qos_profile_sensor_data
        self.create_subscription(NavSatFix, contract.GNSS_FIX, self._on_fix, sd)
        self.create_subscription(Odometry, contract.ODOMETRY, self._on_odom, 10)
        for side in contract.SONAR_TRANSDUCERS:
            self.create_subscription(
                Range, contract.SONAR_DEPTH[side], lambda m, s=side: self._on_depth(s, m), sd
            )
        self.create_subscription(Temperature, contract.SONAR_WATER_TEMPERATURE, self._on_temp, sd)
        self.create_subscription(BatteryState, contract.BATTERY, self._on_battery, sd)
        self.create_subscription(String, contract.MISSION_PLAN, self._on_plan, LATCHED)
        self.create_subscription(String, contract.GUIDANCE_PROGRESS, self._on_progress, 10)
        self.create_subscription(Float64, contract.GUIDANCE_CROSS_TRACK_ERROR, self._on_cte, 10)
        self.create_subscription(String, contract.CONTROL_MODE, self._on_mode, LATCHED)
        self.create_subscription(PointCloud2, contract.OBSTACLES, self._on_obstacles, 10)
        self.create_subscription(String, contract.CONTROL_STATUS, self._on_status, LATCHED)
        self.create_subscription(String, contract.CONTROL_RESPONSE, self._on_response, 20)
        self.create_subscription(String, contract.MISSION_STATUS, self._on_mission_status, 5)
        self.create_subscription(String, contract.MISSION_PREVIEW, self._on_preview, 5)

        try:
            port = self.server.start(cfg.address, cfg.port)
        except OSError as exc:
            raise ValueError(f"cannot listen on {cfg.address}:{cfg.port}: {exc}") from exc
        self.port = port
        if cfg.info_file:
            try:
                write_info(
                    cfg.info_file,
                    cfg.address,
                    port,
                    self.secret if generated else None,
                    self.secret_reason,
                )
            except OSError as exc:
                raise ValueError(f"cannot write info_file {cfg.info_file}: {exc}") from exc
        self.get_logger().info(
            f"shore link listening on {cfg.address}:{port} ({P.SCHEMA}); telemetry "
            f"{cfg.telemetry_rate:g} Hz{', read-only without auth' if cfg.telemetry_without_auth else ''}"
            f"; up to {cfg.max_observers} read-only observers"
        )
        self.create_timer(1.0 / cfg.telemetry_rate, self._telemetry)
        self.create_timer(0.02, self._drain)
        self.diag = DiagnosticsTimer(self, self._diagnostics)

    def _secret_configured(self) -> bool:
        return bool(self.cfg.secret_file or os.environ.get(P.ENV_SECRET))

    def close(self) -> None:
        self.server.stop()

    def destroy_node(self):
        self.server.stop()
        return super().destroy_node()

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _log_from_io(self, level: str, text: str) -> None:
        # called from the I/O thread: hand over to the ROS thread, bounded
        if len(self._logs) == self._logs.maxlen:
            self._log_dropped += 1
        self._logs.append((level, text))

    # ------------------------------------------------------------------ telemetry in
    def _on_fix(self, m: NavSatFix) -> None:
        self.tel.fix = (self._now(), m.latitude, m.longitude, int(m.status.status))

    def _on_odom(self, m: Odometry) -> None:
        x, y, yaw, u, v, _ = odometry_state(m)
        self.tel.odom = (self._now(), x, y, yaw, math.hypot(u, v))

    def _on_depth(self, side: str, m: Range) -> None:
        self.tel.depth[side] = (self._now(), m.range)

    def _on_temp(self, m: Temperature) -> None:
        self.tel.temp = (self._now(), m.temperature)

    def _on_battery(self, m: BatteryState) -> None:
        self.tel.battery = (self._now(), m.voltage, m.percentage)

    def _on_cte(self, m: Float64) -> None:
        self.tel.cte = (self._now(), m.data)

    def _on_mode(self, m: String) -> None:
        self.tel.mode = m.data[:32]

    def _on_obstacles(self, m: PointCloud2) -> None:
        try:
            self.tel.obstacles = (self._now(), unpack_tracks(m.data))
        except ValueError:  # not the TRACK_FIELDS layout
            self.counters["bad_obstacles"] += 1

    def _json(self, text: str, what: str):
        try:
            obj = json.loads(text)
        except (ValueError, RecursionError):
            obj = None
        if not isinstance(obj, dict):
            self.counters[f"bad_{what}"] += 1
            return None
        return obj

    def _on_status(self, m: String) -> None:
        st = self._json(m.data, "status")
        if st is not None and isinstance(st.get("failsafes"), list):
            self.tel.failsafes = [str(f)[:40] for f in st["failsafes"][:20]]

    def _on_progress(self, m: String) -> None:
        pr = self._json(m.data, "progress")
        if pr is not None:
            self.tel.progress = {"t": self._now(), **pr}

    def _on_plan(self, m: String) -> None:
        plan = self._json(m.data, "plan")
        if plan is None:
            return
        try:
            self.tel.plan_id += 1
            msg = P.path_message(plan, self.tel.plan_id, self.cfg.max_path_points)
        except (KeyError, TypeError, ValueError) as exc:
            self.counters["bad_plan"] += 1
            self.get_logger().warn(f"mission/plan not usable for the path message: {exc!r}")
            return
        self.tel.plan = plan
        self.server.set_path(msg)

    def _telemetry(self) -> None:
        if self.server.stats()["clients"] == 0:
            return
        now = self._now()
        kw = self.tel.fields(now)
        self._seq += 1
        msg = P.telemetry_message(
            self._seq,
            now,
            mode=self.tel.mode,
            failsafes=self.tel.failsafes,
            simulated=self.cfg.simulated,
            **kw,
        )
        self.server.broadcast_telemetry(msg)

    # ------------------------------------------------------------------ commands
    def _drain(self) -> None:
        while self._logs:
            level, text = self._logs.popleft()
            # one call site per severity: rclpy's logger caches the severity per call site
            if level == "error":
                self.get_logger().error(text)
            elif level == "warn":
                self.get_logger().warn(text)
            else:
                self.get_logger().info(text)
        if self._log_dropped:
            self.get_logger().warn(f"{self._log_dropped} shore link log lines dropped")
            self._log_dropped = 0
        for _ in range(100):
            try:
                item = self.server.inbound.get_nowait()
            except Exception:  # queue.Empty
                break
            self._command(*item)
        for client, cid, name, why in self.requests.expired(self._now()):
            planner = name in ("mission", "preview")
            self.counters["planner_timeouts" if planner else "arbiter_timeouts"] += 1
            self.server.send(client, P.ack(cid, name, False, why))

    def _command(self, client: int, cid, name: str, args: dict) -> None:
        now = self._now()
        if name == "_disconnected":
            if client == self._gui_client:
                self._gui_client = None
                self._publish_request({"request": "link_lost"})
            return
        self.counters[f"cmd_{name}"] += 1
        if name == "gui_thrust":
            self._gui_client = client
            if "port" in args:
                msg = Vector3Stamped()
                fill_stamp(msg.header.stamp, now)
                msg.header.frame_id = contract.BASE_FRAME
                msg.vector.x, msg.vector.y = args["port"], args["stbd"]
                self.pub_gui_thrust.publish(msg)
            else:
                w = WrenchStamped()
                fill_stamp(w.header.stamp, now)
                w.header.frame_id = contract.BASE_FRAME
                w.wrench.force.x, w.wrench.torque.z = args["tau_u"], args["tau_r"]
                self.pub_gui.publish(w)
            self.server.send(client, P.ack(cid, name, True, "published on the gui source"))
            return
        if name in P.ARBITER_COMMANDS:
            rid = self.requests.to_arbiter(client, cid, name, now)
            self._publish_request({"id": rid, "request": name, **args})
            return
        if name == "preview":
            pid = self.requests.to_preview(client, cid, now)
            req = {**P.mission_request(args), "preview": pid}
            self.pub_mission.publish(String(data=json.dumps(req)))
            return
        if name == "mission":
            if not self.requests.to_planner(client, cid, now):
                self.server.send(
                    client, P.ack(cid, name, False, "a mission request is already pending")
                )
                return
            self.pub_mission.publish(String(data=json.dumps(P.mission_request(args))))
            return
        self.server.send(client, P.ack(cid, name, False, f"command {name!r} not handled"))

    def _publish_request(self, req: dict) -> None:
        self.pub_request.publish(String(data=json.dumps(req)))

    def _on_response(self, m: String) -> None:
        resp = self._json(m.data, "response")
        if resp is None:
            return
        entry = self.requests.arbiter_answer(resp.get("id"))
        if entry is None:
            return
        client, cid, name = entry
        ok = bool(resp.get("ok"))
        reason = str(resp.get("reason", ""))[:300]
        mode = resp.get("mode") if isinstance(resp.get("mode"), str) else None
        self.server.send(client, P.ack(cid, name, ok, reason, mode=mode))

    def _on_preview(self, m: String) -> None:
        ans = self._json(m.data, "preview")
        entry = self.requests.preview_answer(ans.get("preview")) if isinstance(ans, dict) else None
        if entry is None:
            return
        client, cid = entry
        extra = {"lines": ans.get("lines") if isinstance(ans.get("lines"), int) else None}
        if ans.get("accepted") and isinstance(ans.get("plan"), dict):
            try:
                extra["path"] = P.path_message(ans["plan"], 0, self.cfg.max_path_points)
            except (KeyError, TypeError, ValueError) as exc:
                self.counters["bad_preview"] += 1
                ans = {"accepted": False, "reason": f"the previewed plan is not usable: {exc!r}"}
        reason = str(ans.get("reason", ""))[:300]
        self.server.send(client, P.ack(cid, "preview", bool(ans.get("accepted")), reason, **extra))

    def _on_mission_status(self, m: String) -> None:
        st = self._json(m.data, "mission_status")
        if st is None:
            return
        accepted = bool(st.get("accepted"))
        reason = str(st.get("reason", ""))[:300]
        lines = st.get("lines") if isinstance(st.get("lines"), int) else None
        answered = self.requests.planner_answer()
        if answered is not None:
            client, cid = answered
            self.server.send(client, P.ack(cid, "mission", accepted, reason, lines=lines))
        self.server.broadcast(
            {
                "schema": P.SCHEMA,
                "type": "event",
                "event": "mission_status",
                "accepted": accepted,
                "reason": reason,
                "lines": lines,
            }
        )

    # ------------------------------------------------------------------ diagnostics
    def _diagnostics(self) -> Status:
        st = self.server.stats()
        rss = rss_bytes()
        # every condition that holds is said: one warning must not hide another
        warnings = []
        if self.secret is None:
            warnings.append(f"commands disabled: {self.secret_reason}")
        if rss > self.cfg.max_rss_mb * 1e6:
            warnings.append(f"resident memory {rss / 1e6:.0f} MB > {self.cfg.max_rss_mb:g} MB")
        level, message = (
            OK,
            (
                f"{st['clients']} clients, {st['authenticated']} authenticated, "
                f"{st['observers']} observing"
            ),
        )
        if warnings:
            level, message = WARN, "; ".join(warnings)
        if not self.server.alive:
            level, message = ERROR, "; ".join(["the socket thread has stopped"] + warnings)
        values = dict(st)
        values.update(self.counters)
        values["rss_mb"] = round(rss / 1e6, 1)
        values["port"] = self.port
        values["pending_requests"] = len(self.requests.pending)
        return Status(level=level, message=message, values=values)


def main(args=None) -> int:
    return run_node(ShoreLinkNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
