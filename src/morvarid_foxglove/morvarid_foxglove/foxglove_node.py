"""foxglove_node: the live graph served to Foxglove / Lichtblick (Foxglove SDK, read-only).

Subscribes ``gnss/fix``, ``odometry/filtered``, ``mission/plan``, ``guidance/progress``;
serves on ``address:port`` (loopback only) the channels of ``live.CHANNELS``: the fix
(foxglove.LocationFix), odometry (foxglove.Odometry), the plan and the track
(foxglove.GeoJSON) and the scene (foxglove.SceneUpdate), the last three at
``scene_rate``. Publishes ``diagnostics`` only. Conversion: ``live.py``.
"""

from __future__ import annotations

import json

import foxglove
from foxglove.channels import (
    GeoJsonChannel,
    LocationFixChannel,
    OdometryChannel,
    SceneUpdateChannel,
)
from morvarid_common import contract
from morvarid_common.angles import msg_yaw
from morvarid_common.config import declare_config
from morvarid_common.diagnostics import DiagnosticsTimer, Status
from morvarid_common.qos import LATCHED
from morvarid_common.runner import run_node
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import String

from .config import FoxgloveConfig
from .live import CHANNELS, LiveGraph


class FoxgloveNode(Node):
    def __init__(self, **kwargs):
        super().__init__("foxglove", **kwargs)
        self.cfg = cfg = declare_config(self, FoxgloveConfig)
        self.live = LiveGraph(cfg.simulated, cfg.track_spacing, cfg.max_track_points)
        meta = {"source": self.live.source}
        self.fox = foxglove.Context()  # the node's own (two nodes in a process never share)
        self.ch = {k: cls(CHANNELS[k], metadata=meta, context=self.fox) for k, cls in (
            ("fix", LocationFixChannel), ("odometry", OdometryChannel), ("plan", GeoJsonChannel),
            ("track", GeoJsonChannel), ("scene", SceneUpdateChannel))}  # fmt: skip
        self.server = foxglove.start_server(
            name="morvarid", host=cfg.address, port=cfg.port, context=self.fox
        )
        self.get_logger().info(
            f"Foxglove server on ws://{cfg.address}:{self.server.port} (read-only, "
            f"{self.live.source} data): open it in Foxglove or Lichtblick"
        )
        self.create_subscription(NavSatFix, contract.GNSS_FIX, self._fix, qos_profile_sensor_data)
        self.create_subscription(Odometry, contract.ODOMETRY, self._odom, 10)
        self.create_subscription(String, contract.MISSION_PLAN, self._plan, LATCHED)
        self.create_subscription(String, contract.GUIDANCE_PROGRESS, self._progress, 10)
        self.create_timer(1.0 / cfg.scene_rate, self._tick)
        self.diag = DiagnosticsTimer(self, self._status)

    def _ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _fix(self, m: NavSatFix) -> None:
        t = self._ns()
        fix = self.live.fix(t * 1e-9, m.latitude, m.longitude, m.altitude, m.status.status,
                            m.position_covariance, m.position_covariance_type)  # fmt: skip
        if fix is not None:
            self.ch["fix"].log(fix, log_time=t)

    def _odom(self, m: Odometry) -> None:
        p, v = m.pose.pose, m.twist.twist
        t = self._ns()
        odom = self.live.odometry(t * 1e-9, p.position.x, p.position.y, msg_yaw(p.orientation),
                                  v.linear.x, v.linear.y, v.angular.z)  # fmt: skip
        self.ch["odometry"].log(odom, log_time=t)

    def _plan(self, m: String) -> None:
        try:
            plan = json.loads(m.data)
        except (ValueError, RecursionError):
            plan = None
        if not isinstance(plan, dict):
            self.live.counters["bad_plan"] += 1
        geo = self.live.plan(plan) if isinstance(plan, dict) else None
        if geo is None:
            self.get_logger().warn("mission/plan: not a usable morvarid.plan/1 plan")
            return
        self.ch["plan"].log(geo, log_time=self._ns())

    def _progress(self, m: String) -> None:
        try:
            pr = json.loads(m.data)
        except (ValueError, RecursionError):
            pr = None
        if isinstance(pr, dict):
            self.live.progress(pr)

    def _tick(self) -> None:
        t = self._ns()
        self.ch["scene"].log(self.live.scene(t * 1e-9), log_time=t)
        self.ch["track"].log(self.live.track_geojson(), log_time=t)
        plan = self.live.plan_geojson()  # again for clients that joined after it came
        if plan is not None:
            self.ch["plan"].log(plan, log_time=t)

    def _status(self) -> Status:
        c = self.live.counters
        level = 1 if c["bad_plan"] else 0
        return Status(level, f"serving on port {self.server.port}" + (
            f", {c['bad_plan']} unusable plans" if c["bad_plan"] else ""), dict(c))  # fmt: skip

    def destroy_node(self):
        self.server.stop()
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(FoxgloveNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
