"""``obstacle_node`` (node name ``obstacles``): lidar scan + ultrasonic ring -> tracks.

Subscribes ``odometry/filtered``, ``lidar/scan`` and ``ultrasonic/range_<i>``; on each
scan publishes the confirmed tracks on ``obstacles`` (PointCloud2 in map, fields
``obstacles.TRACK_FIELDS``); counts and per-scan cost on ``diagnostics``. Mounts from
the vessel file; the pure layer is ``pipeline.ObstaclePipeline``.
"""

from __future__ import annotations

import math

from morvarid_bathy import vessel
from morvarid_common import contract, qos
from morvarid_common.angles import msg_yaw
from morvarid_common.config import declare_config
from morvarid_common.diagnostics import DiagnosticsTimer, Status
from morvarid_common.obstacles import TRACK_FIELDS, pack_tracks
from morvarid_common.runner import run_node
from morvarid_common.timeutil import stamp_to_sec
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import LaserScan, PointCloud2, PointField, Range

from .pipeline import ObstaclePipeline
from .tracker import TrackerConfig

_FIELDS = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
           for i, n in enumerate(TRACK_FIELDS)]  # fmt: skip


class ObstacleNode(Node):
    def __init__(self, **kwargs):
        super().__init__("obstacles", **kwargs)
        cfg = declare_config(self, TrackerConfig)
        vc = vessel.load(cfg.vessel_file or vessel.default_path())
        lidar = vc.lidar.xy_yaw if vc.lidar is not None else (0.0, 0.0, 0.0)
        self.core = ObstaclePipeline(cfg, lidar, [m.xy_yaw for m in vc.ultrasonic])
        self.pub = self.create_publisher(
            PointCloud2, contract.OBSTACLES, qos.profile(contract.OBSTACLES)
        )
        self.create_subscription(Odometry, contract.ODOMETRY, self._on_odom, qos.reliable(50))
        self.create_subscription(LaserScan, contract.LIDAR_SCAN, self._on_scan, qos.SENSOR)
        for i, name in enumerate(contract.ULTRASONIC_RANGES[: len(vc.ultrasonic)]):
            self.create_subscription(Range, name, lambda m, i=i: self.core.ultrasonic(
                i, stamp_to_sec(m.header.stamp), m.range, m.field_of_view), qos.SENSOR)  # fmt: skip
        self._started = self._now()
        self.diagnostics = DiagnosticsTimer(
            self, lambda: Status(*self.core.status(self._now(), self._started))
        )

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_odom(self, m: Odometry) -> None:
        yaw, v = msg_yaw(m.pose.pose.orientation), m.twist.twist.linear
        c, s = math.cos(yaw), math.sin(yaw)  # the twist is in base_link
        p = m.pose.pose.position
        self.core.odometry(stamp_to_sec(m.header.stamp), p.x, p.y, yaw, c * v.x - s * v.y,
                           s * v.x + c * v.y, m.twist.twist.angular.z)  # fmt: skip

    def _on_scan(self, m: LaserScan) -> None:
        tracks = self.core.scan(stamp_to_sec(m.header.stamp), m.ranges, m.angle_min,
                                m.angle_increment, m.range_min, m.range_max)  # fmt: skip
        if tracks is None:
            return
        out = PointCloud2(height=1, width=len(tracks), fields=_FIELDS, is_bigendian=False,
                          point_step=4 * len(TRACK_FIELDS), is_dense=True)  # fmt: skip
        out.row_step = out.point_step * len(tracks)
        out.header.stamp, out.header.frame_id = m.header.stamp, contract.MAP_FRAME
        out.data = pack_tracks(tracks)
        self.pub.publish(out)


def main(args=None) -> int:
    return run_node(lambda: ObstacleNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
