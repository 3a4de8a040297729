#!/usr/bin/env python3
"""Benchmark of ``bathy_node`` at the graph's nominal rates (issue 14 targets: <= 3 % of
a core, a sounding out within 100 ms of its sonar message).

Starts ``bathy_node`` as its own process (wall clock) and, from this process, publishes
``odometry/filtered`` at 20 Hz (the EKF's rate: a boat on a straight line at 1.1 m/s)
and the three ``sonar/<name>/depth`` at 5 Hz each (SIMULATED depths of 6 m); receives
``bathy/soundings``. Printed: the node's CPU (its /proc utime + stime over the measured
window, after a warm-up) as % of one core and as a ratio to the 3 % target; the
latency from each sonar message's publication to its sounding's arrival here (median,
95th percentile, max) and its ratio to the 100 ms target.

Usage: bench/bench_bathy_node.py [--duration 30] [--warmup 5] [--domain-id 141]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def _cpu_seconds(pid: int) -> float:
    f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--warmup", type=float, default=5.0)
    ap.add_argument("--domain-id", type=int, default=141)
    a = ap.parse_args(argv)
    os.environ["ROS_DOMAIN_ID"] = str(a.domain_id)
    import rclpy
    from morvarid_common import contract, qos
    from morvarid_common.timeutil import fill_stamp, stamp_to_sec
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import PointCloud2, Range

    exe = Path(sys.executable).parent / "bathy_node"
    proc = subprocess.Popen([str(exe)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=os.environ.copy())  # fmt: skip
    rclpy.init()
    node = rclpy.create_node("bench_bathy_node")
    pub_o = node.create_publisher(Odometry, contract.ODOMETRY, qos.reliable(50))
    names = contract.SONAR_TRANSDUCERS
    pub_s = {n: node.create_publisher(Range, contract.sonar_depth(n), qos.SENSOR) for n in names}
    sent: dict[tuple[int, float], float] = {}
    lat: list[float] = []
    t_start = time.monotonic()
    window = {"on": False}

    def on_pts(m: PointCloud2) -> None:
        k = int(np.frombuffer(bytes(m.data), "<f4")[6])
        t0 = sent.pop((k, round(stamp_to_sec(m.header.stamp), 6)), None)
        if t0 is not None and window["on"]:
            lat.append(time.monotonic() - t0)

    node.create_subscription(PointCloud2, contract.BATHY_SOUNDINGS, on_pts, qos.reliable(50))

    def odom() -> None:
        t = time.time()
        m = Odometry()
        fill_stamp(m.header.stamp, t)
        m.header.frame_id = contract.MAP_FRAME
        m.pose.pose.position.x = 1.1 * (time.monotonic() - t_start)
        m.pose.pose.orientation.w = 1.0
        cov = [0.0] * 36
        cov[0] = cov[7] = 0.09
        cov[35] = 1e-4
        m.pose.covariance = cov
        m.twist.twist.linear.x = 1.1
        pub_o.publish(m)

    def sonar() -> None:
        t = time.time()
        for k, n in enumerate(names):
            m = Range()
            fill_stamp(m.header.stamp, t)
            m.range = 6.0 + 0.03 * np.random.standard_normal()
            sent[(k, round(stamp_to_sec(m.header.stamp), 6))] = time.monotonic()
            pub_s[n].publish(m)

    node.create_timer(0.05, odom)
    node.create_timer(0.2, sonar)
    try:
        # wait for the node to answer, then warm up
        while time.monotonic() - t_start < 60 and not node.count_publishers(
            contract.BATHY_SOUNDINGS
        ):
            rclpy.spin_once(node, timeout_sec=0.1)
        t_w = time.monotonic()
        while time.monotonic() - t_w < a.warmup:
            rclpy.spin_once(node, timeout_sec=0.05)
        window["on"] = True
        c0, w0 = _cpu_seconds(proc.pid), time.monotonic()
        while time.monotonic() - w0 < a.duration:
            rclpy.spin_once(node, timeout_sec=0.05)
        c1, w1 = _cpu_seconds(proc.pid), time.monotonic()
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
        node.destroy_node()
        rclpy.shutdown()
    cpu = 100.0 * (c1 - c0) / (w1 - w0)
    n_exp = int(a.duration / 0.2) * 3
    print(f"bathy_node at 20 Hz odometry + 3 x 5 Hz sonar, {w1 - w0:.0f} s (SIMULATED input):")
    print(f"  CPU {cpu:.2f} % of a core (target <= 3 %: ratio {cpu / 3.0:.2f})")
    if lat:
        ms = 1000 * np.array(lat)
        print(f"  soundings out {len(ms)} of about {n_exp}; latency median {np.median(ms):.1f} ms, "
              f"95 % {np.percentile(ms, 95):.1f} ms, max {ms.max():.1f} ms "
              f"(target <= 100 ms: ratio of the max {ms.max() / 100:.2f})")  # fmt: skip
    else:
        print("  no sounding came back")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
