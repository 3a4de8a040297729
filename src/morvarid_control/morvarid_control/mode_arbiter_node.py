"""mode_arbiter_node: the live command source of highest priority drives the mixer.

Thin adapter around ``arbiter.Arbiter`` (the modes, priorities and failsafes are
documented there and in the package README).

Design notes: ``docs/design/control.md``, section ``morvarid_control.mode_arbiter_node``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from morvarid_common import contract
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.msgs import odometry_state
from morvarid_common.qos import LATCHED
from morvarid_common.runner import run_node
from morvarid_common.timeutil import fill_stamp
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import (
    qos_profile_sensor_data,
)
from sensor_msgs.msg import BatteryState, NavSatFix, NavSatStatus
from std_msgs.msg import Bool, String

from .arbiter import SOURCES, Arbiter, ArbiterConfig
from .point_control import PointControlConfig


@dataclass(frozen=True)
class ArbiterNodeConfig:
    """Parameters of the node alone (the arbiter's are ``arbiter.ArbiterConfig``)."""

    publish_on_command: bool = param(
        True,
        "step and publish at once on each command of the driving source; the timer then "
        "publishes only news or when nothing went out since its previous tick (false: "
        "every tick)",
    )

    def validate(self) -> None:
        pass


class ModeArbiterNode(Node):
    def __init__(self, **kwargs):
        super().__init__("mode_arbiter", **kwargs)
        self.cfg = declare_config(self, ArbiterConfig)
        self.point_cfg = declare_config(self, PointControlConfig, prefix="hold.")
        self.node_cfg = declare_config(self, ArbiterNodeConfig)
        self.arbiter = Arbiter(self.cfg, self.point_cfg)
        self.bad_json = 0
        self._last_status = None
        self._last_cmd: tuple[float, float] | None = None
        self._pub_since_tick = False
        self.published = 0
        self.published_on_command = 0
        self.ticks_quiet = 0
        self.pub_cmd = self.create_publisher(WrenchStamped, contract.CONTROL_CMD_WRENCH, 10)
        self.pub_mode = self.create_publisher(String, contract.CONTROL_MODE, LATCHED)
        self.pub_status = self.create_publisher(String, contract.CONTROL_STATUS, LATCHED)
        self.pub_resp = self.create_publisher(String, contract.CONTROL_RESPONSE, 20)
        topics = dict(contract.CMD)
        topics["auto"] = contract.GUIDANCE_CMD_WRENCH
        for src in SOURCES:
            self.create_subscription(
                WrenchStamped, topics[src], lambda m, s=src: self._on_wrench(s, m), 10
            )
            self.create_subscription(
                Vector3Stamped, contract.cmd_thrust(src), lambda m, s=src: self._on_thrust(s, m), 10
            )
        self.create_subscription(Odometry, contract.ODOMETRY, self._on_odom, 10)
        self.create_subscription(
            NavSatFix, contract.GNSS_FIX, self._on_fix, qos_profile_sensor_data
        )
        self.create_subscription(
            BatteryState, contract.BATTERY, self._on_battery, qos_profile_sensor_data
        )
        self.create_subscription(String, contract.CONTROL_REQUEST, self._on_request, 20)
        self.create_subscription(
            Bool, contract.BATHY_SHALLOW_WATER,
            lambda m: self.arbiter.shallow_water(self._now(), m.data), LATCHED,
        )  # fmt: skip
        self.create_subscription(String, contract.MISSION_PLAN, self._on_plan, LATCHED)
        self.timer = self.create_timer(1.0 / self.cfg.rate, self._on_timer)
        self.diag = DiagnosticsTimer(self, self._diagnostics)
        self._publish_mode(self.arbiter.mode)
        on_cmd = " and on the driving source's commands" if self.node_cfg.publish_on_command else ""
        self.get_logger().info(
            f"mode arbiter at {self.cfg.rate:g} Hz{on_cmd}: priority manual > rc > gui > auto; "
            f"auto {'armed' if self.arbiter.auto_armed else 'waits for start'}; "
            f"gui loss -> {self.cfg.gui_loss_action}, no source -> {self.cfg.no_source_action}, "
            f"EKF -> {self.cfg.ekf_action}, battery low -> {self.cfg.battery_low_action}"
        )

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # ------------------------------------------------------------------ inputs
    def _on_wrench(self, source: str, msg: WrenchStamped) -> None:
        ok = self.arbiter.command(source, self._now(), msg.wrench.force.x, msg.wrench.torque.z)
        self._on_command(source, ok)

    def _on_thrust(self, source: str, msg: Vector3Stamped) -> None:
        ok = self.arbiter.thrust(source, self._now(), msg.vector.x, msg.vector.y)
        self._on_command(source, ok)

    def _on_command(self, source: str, ok: bool) -> None:
        if ok and self.node_cfg.publish_on_command and self.arbiter.mode == source:
            self.published_on_command += 1
            self._step()

    def _on_odom(self, msg: Odometry) -> None:
        c = msg.pose.covariance
        var = max(c[0], c[7])
        pos_std = math.sqrt(var) if var >= 0 else -1.0
        yaw_std = math.sqrt(c[35]) if c[35] >= 0 else -1.0
        self.arbiter.odometry(self._now(), *odometry_state(msg), pos_std, yaw_std)

    def _on_fix(self, msg: NavSatFix) -> None:
        valid = (
            msg.status.status >= NavSatStatus.STATUS_FIX
            and math.isfinite(msg.latitude)
            and math.isfinite(msg.longitude)
        )
        self.arbiter.gnss(self._now(), valid)

    def _on_battery(self, msg: BatteryState) -> None:
        self.arbiter.battery(self._now(), msg.voltage, msg.percentage)

    def _on_plan(self, msg: String) -> None:
        """The geofence from the plan's mission area (``area``: ENU corners) and path."""
        try:
            d = json.loads(msg.data)
            area, path = d.get("area"), d.get("points")
        except (ValueError, AttributeError, RecursionError):
            area = path = None
        if not self.arbiter.set_geofence(area, path) or area is None:
            self.get_logger().warn("mission/plan has no usable area: geofence off")

    def _on_request(self, msg: String) -> None:
        try:
            req = json.loads(msg.data)
        except (ValueError, RecursionError):
            self.bad_json += 1
            req = None
        t = self._now()
        if req is None:
            resp = self.arbiter.request(t, None)
            rid = None
        else:
            resp = self.arbiter.request(t, req)
            rid = req.get("id") if isinstance(req, dict) else None
        name = req.get("request") if isinstance(req, dict) else None
        if name == "link_lost":
            self.get_logger().warn("shore link reports the GUI client lost")
        elif not resp.ok:
            self.get_logger().warn(f"request {name!r} refused: {resp.reason}")
        else:
            self.get_logger().info(f"request {name!r}: {resp.reason}")
        out = {"id": rid, "request": name, "ok": resp.ok, "reason": resp.reason}
        self._step()  # act on the request now, and report the mode it leads to
        out["mode"] = self.arbiter.mode
        self.pub_resp.publish(String(data=json.dumps(out)))

    # ------------------------------------------------------------------ step
    def _on_timer(self) -> None:
        self._step(tick=self.node_cfg.publish_on_command and self._pub_since_tick)
        self._pub_since_tick = False

    def _step(self, tick: bool = False) -> None:
        """Step the arbiter now and publish its command (a quiet ``tick`` only news)."""
        t = self._now()
        out = self.arbiter.step(t)
        cmd = (float(out.tau_u), float(out.tau_r))
        if tick and not out.switched and cmd == self._last_cmd:
            self.ticks_quiet += 1
        else:
            msg = WrenchStamped()
            fill_stamp(msg.header.stamp, t)
            msg.header.frame_id = contract.BASE_FRAME
            msg.wrench.force.x, msg.wrench.torque.z = cmd
            self.pub_cmd.publish(msg)
            self._last_cmd = cmd
            self._pub_since_tick = True
            self.published += 1
        if out.switched:
            sw = self.arbiter.switches[-1]
            text = f"mode {sw.previous} -> {sw.mode}: {sw.reason}"
            if sw.mode in ("stop", "hold", "return") and "failsafe" in sw.reason:
                self.get_logger().warn(text)
            else:
                self.get_logger().info(text)
            self._publish_mode(out.mode)
        status = self.arbiter.status(t)
        key = json.dumps({k: v for k, v in status.items() if k != "source_age"}, sort_keys=True)
        if key != self._last_status:
            self._last_status = key
            self.pub_status.publish(String(data=json.dumps(status)))

    def _publish_mode(self, mode: str) -> None:
        self.pub_mode.publish(String(data=mode))

    def _diagnostics(self) -> Status:
        t = self._now()
        a = self.arbiter
        st = a.status(t)
        c = a.counters
        fs = st["failsafes"]
        level = OK
        if fs:
            level = ERROR if a.mode == "stop" else WARN
        values = {
            "mode": a.mode,
            "reason": a.reason,
            "failsafes": ",".join(fs) or "none",
            "auto_armed": a.auto_armed,
            "gui_enabled": a.gui_enabled,
            "office": a.office or "none",
            "switches": c.switches,
            "last_switch": (
                f"{a.switches[-1].previous}->{a.switches[-1].mode} ({a.switches[-1].reason})"
                if a.switches
                else "none"
            ),
            "bad_commands": c.bad_commands,
            "bad_odometry": c.bad_odometry,
            "bad_battery": c.bad_battery,
            "bad_requests": c.bad_requests + self.bad_json,
            "bad_geofence": c.bad_geofence,
            "shallow_water": st["shallow_water"],
            "back_off": "none" if st["back_off"] is None else st["back_off"]["phase"],
            "geofence": "off"
            if st["geofence"] is None
            else f"{'armed' if st['geofence']['armed'] else 'not armed'}, "
            f"{st['geofence']['outside_m']} m outside the area and path "
            f"(margin {st['geofence']['margin_m']:g} m)",
            "refused_requests": c.refused_requests,
            "time_jumps": c.time_jumps,
            "published": self.published,
            "published_on_command": self.published_on_command,
            "ticks_quiet": self.ticks_quiet,
        }
        for src, age in st["source_age"].items():
            values[f"{src}_age"] = "never" if age is None else age
            values[f"{src}_commands"] = c.commands[src]
        for name, n in sorted(c.failsafe_triggers.items()):
            values[f"failsafe_{name}"] = n
        return Status(level=level, message=f"{a.mode}: {a.reason}", values=values)


def main(args=None) -> int:
    return run_node(ModeArbiterNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
