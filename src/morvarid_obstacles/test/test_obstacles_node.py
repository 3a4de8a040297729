"""sim_hull_node with an obstacle file and obstacle_node in-process (private domain):
the simulated lidar and ultrasonic ring on their topics and frames, a buoy tracked on
``obstacles`` in map."""

from __future__ import annotations

import math

import pytest
import rclpy
from morvarid_common import contract
from morvarid_common.obstacles import TRACK_FIELDS, unpack_tracks
from morvarid_common.testing import NodeTestContext
from morvarid_obstacles.obstacle_node import ObstacleNode
from morvarid_sim.sim_hull_node import SimHullNode
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import LaserScan, PointCloud2, Range


def test_a_simulated_buoy_is_tracked_in_map(tmp_path):
    world = tmp_path / "obstacles.yaml"
    world.write_text("obstacles:\n  - {circle: [12.0, 2.0, 1.0], name: buoy}\n")
    sim_params = {"use_sim_time": True, "run_dir": str(tmp_path / "run"), "speedup": 4.0,
                  "lockstep": False, "obstacles_file": str(world)}  # fmt: skip
    with NodeTestContext() as ctx:
        sim = SimHullNode(context=ctx.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in sim_params.items()])  # fmt: skip
        obs = ObstacleNode(
            context=ctx.context, parameter_overrides=[Parameter("use_sim_time", value=True)]
        )
        probe = rclpy.create_node("obstacle_probe", context=ctx.context)
        odom = probe.create_publisher(Odometry, contract.ODOMETRY, 50)
        # the EKF's place: the simulator's truth as the odometry (this test is the wiring)
        probe.create_subscription(Odometry, contract.SIM_GROUND_TRUTH, odom.publish, 50)
        scans, ranges, clouds = [], {}, []
        probe.create_subscription(LaserScan, contract.LIDAR_SCAN, scans.append,
                                  qos_profile_sensor_data)  # fmt: skip
        for name in contract.ULTRASONIC_RANGES:
            probe.create_subscription(Range, name, lambda m, n=name: ranges.setdefault(n, m),
                                      qos_profile_sensor_data)  # fmt: skip
        probe.create_subscription(PointCloud2, contract.OBSTACLES, clouds.append, 10)
        ctx.add(sim, obs, probe)

        def tracked():
            return any(
                math.hypot(t.x - 12.0, t.y - 2.0) < 1.5
                for c in clouds
                for t in unpack_tracks(c.data)
            )

        assert ctx.spin_until(tracked, timeout=60.0), obs.core.status()
        sim.close()
    s = scans[-1]
    assert s.header.frame_id == "lidar_link" and len(s.ranges) == 360
    assert s.range_max == 30.0 and s.angle_increment == pytest.approx(2 * math.pi / 360)
    assert (
        len(ranges) == 8 and ranges[contract.ultrasonic(0)].header.frame_id == "ultrasonic_0_link"
    )
    assert ranges[contract.ultrasonic(0)].radiation_type == Range.ULTRASOUND
    c = clouds[-1]
    assert c.header.frame_id == "map" and [f.name for f in c.fields] == list(TRACK_FIELDS)
    assert c.point_step == 32 and c.width == len(unpack_tracks(c.data))
