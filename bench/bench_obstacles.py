"""Benchmark of obstacle_node (simulated scans): cost per scan, CPU at 10 Hz, false tracks.

1. Cost: the simulated lidar (``morvarid_sim.obstacle_sensors``, defaults: 360 beams,
   30 m, 0.03 m noise, 2 % dropouts, 0.2 % spurious returns) and ultrasonic ring along
   a three-line survey past a buoy, a moored boat, a crossing boat, a pier and the
   shore (a shelf shoaling to the South, 25 m from the first line), with EKF-like pose errors (0.3 m Gauss-Markov,
   0.5 deg). The scans are recorded first; then the pure core
   (``ObstaclePipeline.scan``) is timed on them: per-scan wall time (median, p99, max)
   against the 5 ms target, and CPU seconds per scan x 10 Hz as the share of a core
   (target 5 %). Baseline in the same run: the scan's transform into map alone
   (``scan_points``), as a ratio.
2. The node: obstacle_node as a process fed the recorded scans at 10 Hz, odometry at
   20 Hz and the ring at 8 x 10 Hz for ``--node-seconds`` (real time): its CPU seconds
   over the wall (psutil), against the 5 % target, beside the feeder's own.
3. False tracks: ``--seeds`` seeds of the same survey with no obstacle and no shore, the
   lidar's noise, dropouts and spurious returns at the defaults and at a stress setting
   (dropouts 5 %, spurious 1 %): confirmed tracks (target 0) and the tentative ones the
   confirmation kept out.

    .venv/bin/python bench/bench_obstacles.py [--seeds 50] [--node-seconds 30]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np
from morvarid_common.obstacles import Circle, Polygon
from morvarid_model.seabed import ShelfParams, ShelfSeabed
from morvarid_obstacles.pipeline import ObstaclePipeline
from morvarid_obstacles.tracker import TrackerConfig, scan_points
from morvarid_sim.obstacle_sensors import (
    Lidar,
    LidarParams,
    ShoreMap,
    UltrasonicParams,
    UltrasonicRing,
)

from morvarid_sim.config import SimConfig, parse_mounts

RATE = 10.0
SPEED = 1.1
LIDAR_MOUNT = (0.5, 0.0, 0.0)
WORLD = [
    Circle(20.0, 0.0, 0.6, name="buoy"),
    Circle(60.0, 47.0, 3.0, name="moored boat"),
    Circle(-40.0, 60.0, 2.5, vx=0.8, name="crossing boat"),
    Polygon(((100.0, -10.0), (110.0, -10.0), (110.0, 25.0), (100.0, 25.0)), name="pier"),
]
# shore where the shelf reaches the 0.3 m draft: y = -15 m (+- the relief), in view on
# the first line (y = 10)
SHELF = ShelfParams(depth0=0.9, slope_north=0.04, relief_amplitude=0.2)


def survey_poses():
    """(t, x, y, yaw) at 10 Hz: three 110 m lines 25 m apart (y = 10, 35, 60), turns."""
    out, t = [], 0.0
    for k, y in enumerate((10.0, 35.0, 60.0)):
        x0, x1 = (-20.0, 90.0) if k % 2 == 0 else (90.0, -20.0)
        yaw = 0.0 if x1 > x0 else math.pi
        n = int(abs(x1 - x0) / SPEED * RATE)
        for i in range(n):
            out.append((t, x0 + (x1 - x0) * i / n, y, yaw))
            t += 1 / RATE
        if k < 2:  # a half-circle turn of radius 12.5 m to the next line
            cx, cy = x1, y + 12.5
            n = int(math.pi * 12.5 / SPEED * RATE)
            for i in range(n):
                a = -math.pi / 2 + math.pi * i / n
                s = 1 if x1 > x0 else -1
                out.append((t, cx + s * 12.5 * math.cos(a), cy + 12.5 * math.sin(a),
                            yaw + math.pi * i / n))  # fmt: skip
                t += 1 / RATE
    return out


class PoseError:
    """EKF-like pose error: 0.3 m Gauss-Markov (tau 5 s) per axis, 0.5 deg white yaw."""

    def __init__(self, rng):
        self.rng, self.e = rng, 0.3 * rng.standard_normal(2)

    def __call__(self, pose):
        a = math.exp(-0.1 / 5.0)
        self.e = a * self.e + 0.3 * math.sqrt(1 - a * a) * self.rng.standard_normal(2)
        x, y, yaw = pose
        return x + self.e[0], y + self.e[1], yaw + math.radians(0.5) * self.rng.standard_normal()


def record(obstacles, shore, seed, lidar_params=None, ring=True):
    """[(t, est pose (x, y, yaw, vx, vy), ranges, ring ranges)] along the survey."""
    lidar = Lidar(lidar_params or LidarParams(), LIDAR_MOUNT, np.random.default_rng(seed))
    mounts = parse_mounts(SimConfig().ultrasonic_mounts)
    us = UltrasonicRing(UltrasonicParams(), mounts, np.random.default_rng([seed, 1]))
    err = PoseError(np.random.default_rng([seed, 2]))
    out = []
    for t, x, y, yaw in survey_poses():
        pose = (x, y, yaw)
        r = lidar.scan(pose, obstacles, t, shore)
        rr = us.ranges(pose, obstacles, t, shore) if ring else None
        vx, vy = SPEED * math.cos(yaw), SPEED * math.sin(yaw)
        out.append((t, (*err(pose), vx, vy), r, rr))
    return out, mounts


def run_core(rec, mounts, on_tracks=None):
    """Time the pipeline on the recorded scans: (wall s, CPU s per scan, CPU s, pipeline);
    ``on_tracks(t, tracks)`` (outside the timing) sees each scan's confirmed tracks."""
    p = LidarParams()
    pipe = ObstaclePipeline(TrackerConfig(), LIDAR_MOUNT, mounts)
    walls, cpus = [], []
    cpu0 = time.process_time()
    for t, (x, y, yaw, vx, vy), r, rr in rec:
        t0, c0 = time.perf_counter(), time.thread_time()
        pipe.odometry(t, x, y, yaw, vx, vy, 0.0)
        if rr is not None:
            for i, v in enumerate(rr):
                pipe.ultrasonic(i, t, float(v))
        tracks = pipe.scan(t, r, p.angle_min, p.angle_increment, p.range_min, p.range_max)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.thread_time() - c0)
        if on_tracks is not None and tracks:
            on_tracks(t, tracks)
    return np.array(walls), np.array(cpus), time.process_time() - cpu0, pipe


def run_baseline(rec):
    p = LidarParams()
    cpu0 = time.process_time()
    for _, (x, y, yaw, *_), r, _ in rec:
        scan_points(r, p.angle_min, p.angle_increment, p.range_min, p.range_max, (x, y, yaw),
                    LIDAR_MOUNT)  # fmt: skip
    return time.process_time() - cpu0


class Truth:
    """Distance from a point to the nearest true surface: an obstacle's edge or the shore."""

    def __init__(self, shore: ShoreMap):
        from scipy.spatial import cKDTree

        e, n = np.meshgrid(np.arange(-80.0, 160.0, 0.25), np.arange(-60.0, 110.0, 0.25))
        land = shore.shallow(e.ravel(), n.ravel())
        self.tree = cKDTree(np.column_stack((e.ravel()[land], n.ravel()[land])))

    def distance(self, x: float, y: float, t: float) -> float:
        edge = min(abs(o.at(t).distance(x, y)) for o in WORLD)
        return min(edge, float(self.tree.query((x, y))[0]))


def bench_core() -> list:
    t0 = time.perf_counter()
    shore = ShoreMap(ShelfSeabed(SHELF), 0.3)
    rec, mounts = record(WORLD, shore, seed=1)
    rec_s = time.perf_counter() - t0
    truth, off = Truth(shore), {}

    def check(t, tracks):  # a confirmed track whose circle is 1 m or more off every surface
        for tr in tracks:
            d = truth.distance(tr.x, tr.y, t) - tr.radius
            if d >= 1.0:
                off[tr.id] = max(off.get(tr.id, 0.0), d)

    walls, cpus, cpu, pipe = run_core(rec, mounts, check)
    base = run_baseline(rec)
    n = len(rec)
    c = pipe.tracker.counts
    ms, cms = 1e3 * walls, 1e3 * cpus
    per_scan_cpu = cpu / n
    print(f"== 1. pure core on {n} recorded scans (simulated; {rec_s:.1f} s to record)")
    print(f"points per scan {c.points / n:.0f}, circles per scan {c.clusters / n:.1f}, "
          f"tracks confirmed {c.confirmed}, created {c.created}; confirmed tracks 1 m or more "
          f"off every true surface: {len(off)}"
          + (f" (worst {max(off.values()):.2f} m)" if off else ""))  # fmt: skip
    print(f"wall per scan: median {np.median(ms):.3f} ms, p99 {np.percentile(ms, 99):.3f} ms, "
          f"max {ms.max():.3f} ms (target 5 ms: median {np.median(ms) / 5:.2f}x of it)")  # fmt: skip
    print(f"CPU (thread time) per scan: median {np.median(cms):.3f} ms, p99 "
          f"{np.percentile(cms, 99):.3f} ms, max {cms.max():.3f} ms (wall above it: preemption "
          "by the other work on the 2 cores)")  # fmt: skip
    print(f"CPU per scan {1e3 * per_scan_cpu:.3f} ms -> {100 * per_scan_cpu * RATE:.2f} % of a "
          f"core at 10 Hz (target 5 %); transform alone {1e3 * base / n:.3f} ms "
          f"(the core {cpu / base:.1f}x the transform)")  # fmt: skip
    return rec


def bench_node(rec, seconds: float) -> None:
    """obstacle_node as a process fed at the real rates; its CPU over the wall."""
    import psutil
    import rclpy
    from morvarid_common import contract
    from morvarid_common.testing import NodeProcesses, allocate_domain_id, wait_for
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import LaserScan, PointCloud2, Range

    p = LidarParams()
    node_exe = os.path.join(os.path.dirname(sys.executable), "obstacle_node")
    print(f"== 2. obstacle_node process, {seconds:.0f} s of real time at 10 Hz scans")
    with allocate_domain_id() as lease, NodeProcesses(lease.domain_id) as procs:
        proc = procs.start("obstacles", [node_exe])
        ctx = rclpy.context.Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        feeder = rclpy.create_node("obstacle_feeder", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(feeder)
        try:
            scan_pub = feeder.create_publisher(LaserScan, contract.LIDAR_SCAN,
                                               qos_profile_sensor_data)  # fmt: skip
            odom_pub = feeder.create_publisher(Odometry, contract.ODOMETRY, 50)
            us_pubs = [feeder.create_publisher(Range, n, qos_profile_sensor_data)
                       for n in contract.ULTRASONIC_RANGES]  # fmt: skip
            got = []
            feeder.create_subscription(PointCloud2, contract.OBSTACLES, got.append, 10)
            wait_for(lambda: feeder.count_subscribers(contract.LIDAR_SCAN) > 0, 30.0)
            ps = psutil.Process(proc.pid)
            me = psutil.Process()
            c0, m0, w0 = ps.cpu_times(), me.cpu_times(), time.monotonic()
            k, t_next = 0, time.monotonic()
            while time.monotonic() - w0 < seconds:
                t, (x, y, yaw, vx, vy), r, rr = rec[k % len(rec)]
                st = time.time()
                stamp = (int(st), int((st % 1) * 1e9))
                for _ in (0, 1):  # odometry at 20 Hz
                    o = Odometry()
                    o.header.stamp.sec, o.header.stamp.nanosec = stamp
                    o.header.frame_id = contract.MAP_FRAME
                    o.pose.pose.position.x, o.pose.pose.position.y = x, y
                    o.pose.pose.orientation.z = math.sin(yaw / 2)
                    o.pose.pose.orientation.w = math.cos(yaw / 2)
                    o.twist.twist.linear.x = SPEED
                    odom_pub.publish(o)
                for i, pub in enumerate(us_pubs):
                    m = Range(radiation_type=Range.ULTRASOUND, range=float(rr[i]), max_range=5.0)
                    m.header.stamp.sec, m.header.stamp.nanosec = stamp
                    pub.publish(m)
                s = LaserScan(angle_min=p.angle_min, angle_increment=p.angle_increment,
                              range_min=p.range_min, range_max=p.range_max)  # fmt: skip
                s.header.stamp.sec, s.header.stamp.nanosec = stamp
                s.header.frame_id = "lidar_link"
                s.ranges = r.tolist()
                scan_pub.publish(s)
                k += 1
                t_next += 1 / RATE
                while (left := t_next - time.monotonic()) > 0:
                    ex.spin_once(timeout_sec=min(left, 0.01))
            wall = time.monotonic() - w0
            c1, m1 = ps.cpu_times(), me.cpu_times()
            node_cpu = (c1.user + c1.system) - (c0.user + c0.system)
            feed_cpu = (m1.user + m1.system) - (m0.user + m0.system)
            print(f"scans sent {k} in {wall:.1f} s, track messages back {len(got)}; obstacle_node CPU {node_cpu:.2f} s = "
                  f"{100 * node_cpu / wall:.2f} % of a core (target 5 %); the feeder "
                  f"{100 * feed_cpu / wall:.2f} %; load average {os.getloadavg()[0]:.1f}")  # fmt: skip
            assert proc.poll() is None, procs.log_text("obstacles")
        finally:
            ex.shutdown()
            feeder.destroy_node()
            rclpy.try_shutdown(context=ctx)


def bench_false_tracks(seeds: int) -> None:
    print(f"== 3. false tracks: {seeds} seeds of the survey with no obstacle, no shore")
    for label, lp in (
        ("defaults (dropouts 2 %, spurious 0.2 %)", LidarParams()),
        ("stress (dropouts 5 %, spurious 1 %)", LidarParams(dropout_rate=0.05,
                                                             spurious_rate=0.01)),
    ):  # fmt: skip
        confirmed = tentative = scans = 0
        worst = 0
        for seed in range(seeds):
            rec, mounts = record([], None, seed=1000 + seed, lidar_params=lp)
            *_, pipe = run_core(rec, mounts)
            c = pipe.tracker.counts
            confirmed += c.confirmed
            tentative += c.created
            scans += c.scans
            worst = max(worst, c.confirmed)
        print(f"{label}: {scans} scans, confirmed tracks {confirmed} (target 0, worst seed "
              f"{worst}); tentative tracks the confirmation kept out {tentative}")  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--node-seconds", type=float, default=30.0)
    a = ap.parse_args()
    print(f"load average at start {os.getloadavg()[0]:.1f} (2 cores); all data SIMULATED")
    rec = bench_core()
    if a.node_seconds > 0:
        bench_node(rec, a.node_seconds)
    if a.seeds > 0:
        bench_false_tracks(a.seeds)
    print(f"load average at end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
