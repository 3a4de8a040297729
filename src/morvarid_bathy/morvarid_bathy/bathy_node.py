"""``bathy_node`` (node name ``bathy``): the survey chain live (``live.LiveBathy``).

Subscribes ``odometry/filtered`` and ``sonar/<name>/depth`` of the vessel file's
sounders; publishes each sounding at once on ``bathy/soundings`` (PointCloud2, frame
map: x, y, z = -depth, tvu95, thu95, flag, sounder), the coarse depth/coverage grid
on ``bathy/grid`` (OccupancyGrid, ``grid_period`` s) and ``bathy/shallow_water``
(Bool, latched) when the alarm changes; ``diagnostics`` ERROR while the under-keel
clearance is below ``min_ukc`` (the mode arbiter's shallow-water failsafe acts on the
Bool).
"""

from __future__ import annotations

import array

import numpy as np
from morvarid_common import contract, qos
from morvarid_common.angles import yaw_from_quaternion
from morvarid_common.config import declare_config
from morvarid_common.diagnostics import DiagnosticsTimer, Status
from morvarid_common.runner import run_node
from morvarid_common.timeutil import fill_stamp, stamp_to_sec
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2, PointField, Range
from std_msgs.msg import Bool

from . import vessel
from .live import LiveBathy, LiveConfig

_FIELDS = [
    ("x", 0),
    ("y", 4),
    ("z", 8),
    ("tvu95", 12),
    ("thu95", 16),
    ("flag", 20),
    ("sounder", 24),
]
FLAG_CODES = {"": 0, "range": 1, "no_pose": 2, "spike": 3}


class BathyNode(Node):
    def __init__(self, **kwargs):
        super().__init__("bathy", **kwargs)
        self.cfg = declare_config(self, LiveConfig)
        vc = vessel.load(self.cfg.vessel_file or vessel.default_path())
        self.live = LiveBathy(vc, self.cfg)
        self.names = list(vc.names)
        pub = self.create_publisher
        self.pub_pts = pub(
            PointCloud2, contract.BATHY_SOUNDINGS, qos.profile(contract.BATHY_SOUNDINGS)
        )
        self.pub_grid = pub(OccupancyGrid, contract.BATHY_GRID, qos.profile(contract.BATHY_GRID))
        self.pub_alarm = pub(Bool, contract.BATHY_SHALLOW_WATER, qos.LATCHED)
        self.pub_alarm.publish(Bool(data=False))
        self._alarm = False
        self._grid_count = 0
        self.create_subscription(Odometry, contract.ODOMETRY, self._on_odom, qos.reliable(50))
        for n in self.names:
            self.create_subscription(Range, contract.sonar_depth(n),
                                     lambda m, n=n: self._on_depth(n, m), qos.SENSOR)  # fmt: skip
        self.create_timer(self.cfg.grid_period, self._publish_grid)
        self.diagnostics = DiagnosticsTimer(self, lambda: Status(*self.live.status()))

    def _on_odom(self, m: Odometry) -> None:
        p, c, v, q = (
            m.pose.pose.position,
            m.pose.covariance,
            m.twist.twist.linear,
            m.pose.pose.orientation,
        )
        yaw = float(yaw_from_quaternion(q.x, q.y, q.z, q.w))
        cy, sy = np.cos(yaw), np.sin(yaw)  # twist is in the body frame
        self.live.odometry(stamp_to_sec(m.header.stamp), p.x, p.y, yaw, c[0], c[7], c[1], c[35],
                           cy * v.x - sy * v.y, sy * v.x + cy * v.y)  # fmt: skip

    def _on_depth(self, name: str, m: Range) -> None:
        s = self.live.sounding(name, stamp_to_sec(m.header.stamp), m.range)
        if s is None:
            return
        out = PointCloud2(height=1, width=1, point_step=28, row_step=28, is_dense=True)
        out.header.frame_id = contract.MAP_FRAME
        out.header.stamp = m.header.stamp
        out.fields = [
            PointField(name=k, offset=o, datatype=PointField.FLOAT32, count=1) for k, o in _FIELDS
        ]
        vals = [
            s.x,
            s.y,
            -s.depth,
            s.tvu95,
            s.thu95,
            FLAG_CODES.get(s.flag, 9),
            self.names.index(name),
        ]
        out.data = np.asarray(vals, dtype="<f4").tobytes()
        self.pub_pts.publish(out)
        if self.live.alarm != self._alarm:
            self._alarm = self.live.alarm
            self.pub_alarm.publish(Bool(data=self._alarm))
            log = self.get_logger().error if self._alarm else self.get_logger().info
            log(
                f"shallow water {'ALARM' if self._alarm else 'cleared'}: UKC {self.live.last_ukc:.2f} m"
            )

    def _publish_grid(self) -> None:
        if self.live.origin is None or self._grid_count == self.live.counters.clean:
            return  # nothing new since the last grid
        self._grid_count = self.live.counters.clean
        g = OccupancyGrid()
        g.header.frame_id = contract.MAP_FRAME
        fill_stamp(g.header.stamp, self.get_clock().now().nanoseconds * 1e-9)
        g.info.resolution = float(self.cfg.grid_resolution)
        g.info.width = g.info.height = int(self.cfg.grid_cells)
        g.info.origin.position.x, g.info.origin.position.y = self.live.origin
        g.info.origin.orientation.w = 1.0
        g.data = array.array("b", self.live.grid_values().tobytes())
        self.pub_grid.publish(g)


def main(args=None) -> int:
    return run_node(lambda: BathyNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
