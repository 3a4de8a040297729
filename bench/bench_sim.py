"""Achieved speed-up of sim_hull_node running as fast as it can (speedup 0).

Starts ``sim_hull_node`` as its own process on a private ROS_DOMAIN_ID (allocate_domain_id)
with use_sim_time, listens to its ``clock`` for a few wall seconds from this process, and
prints simulated seconds per wall second (and the node's own CPU use), then stops it.
A second run at speedup 1 gives the baseline ratio of the same run (it should print
about 1.0x: the pacing works). No reader is attached to the ptys, so the run also
exercises the drop-on-full path.

    /work/main/.venv/bin/python bench/bench_sim.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import psutil
import rclpy
from morvarid_common.testing import NodeProcesses, allocate_domain_id
from morvarid_common.timeutil import stamp_to_sec
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

NODE = str(Path(sys.executable).with_name("sim_hull_node"))


def measure(speedup: float, seconds: float, extra: list[str]) -> tuple[float, float, float]:
    """(sim s per wall s from the clock topic, final sim time, node CPU fraction)."""
    lease = allocate_domain_id()
    run_dir = tempfile.mkdtemp(prefix="morvarid-bench-sim-")
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=lease.domain_id)
    node = rclpy.create_node("bench_sim_listener", context=ctx)
    samples: list[tuple[float, float]] = []
    node.create_subscription(
        Clock,
        "clock",
        lambda m: samples.append((time.monotonic(), stamp_to_sec(m.clock))),
        QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT),
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        with NodeProcesses(lease.domain_id) as procs:
            proc = procs.start(
                "sim_hull",
                [
                    NODE,
                    "--ros-args",
                    "-p",
                    "use_sim_time:=true",
                    "-p",
                    f"speedup:={speedup}",
                    "-p",
                    f"run_dir:={run_dir}",
                    *extra,
                ],
            )
            end = time.monotonic() + 20.0
            while not samples and time.monotonic() < end:
                ex.spin_once(timeout_sec=0.05)
            if not samples:
                raise RuntimeError("no clock from sim_hull_node:\n" + procs.log_text("sim_hull"))
            ps = psutil.Process(proc.pid)
            cpu0 = sum(ps.cpu_times()[:2])
            w0 = time.monotonic()
            first = samples[-1]
            while time.monotonic() - w0 < seconds:
                ex.spin_once(timeout_sec=0.05)
            cpu = (sum(ps.cpu_times()[:2]) - cpu0) / (time.monotonic() - w0)
            last = samples[-1]
            rate = (last[1] - first[1]) / (last[0] - first[0])
            return rate, last[1], cpu
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        lease.close()
        shutil.rmtree(run_dir, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    print(f"sim_hull_node, dt 0.01 s, use_sim_time, {args.seconds:.0f} wall s per run")
    base, _, cpu1 = measure(1.0, args.seconds, [])
    print(f"  speedup 1 (paced baseline): {base:7.2f} sim s / wall s, node CPU {cpu1:5.1%}")
    fast, t_end, cpu0 = measure(0.0, args.seconds, [])
    print(
        f"  speedup 0 (full speed):     {fast:7.2f} sim s / wall s, node CPU {cpu0:5.1%}"
        f"  (ratio to the paced baseline {fast / base:.1f}x, sim time reached {t_end:.1f} s)"
    )
    print(f"  per node CPU second (shared box): {fast / max(cpu0, 1e-9):7.1f} sim s")


if __name__ == "__main__":
    main()
