"""Sample the resident memory of every process of a ``morvarid launch`` run over sim time.

Made for issue 23 (memory over a long survey): every ``--interval`` wall seconds it
writes one CSV row per process under the launcher (``--pid``, default: the newest
``morvarid launch``), named by its ``__node:=`` argument or container name, with the
sim time then (the graph's ``/clock``, heard on ``--domain-id``). ``--report`` reads such
a CSV back and prints, per process, the RSS at 10 min of sim time, its largest value
after that and their ratio (the issue's target: flat within 10 %).

    .venv/bin/python tools/rss_watch.py --domain-id 143 --out /tmp/rss.csv &
    .venv/bin/python tools/rss_watch.py --report /tmp/rss.csv
"""

from __future__ import annotations

import argparse
import csv
import os
import re
import sys
import time
from pathlib import Path

import psutil


def process_name(p: psutil.Process) -> str:
    """The node or container a process runs, else its executable."""
    try:
        cmd = p.cmdline()
    except psutil.Error:
        return "?"
    for arg in cmd:
        m = re.match(r"__node:=(\S+)", arg)
        if m:
            return m.group(1)
    for i, arg in enumerate(cmd):
        if arg in ("--container", "--name") and i + 1 < len(cmd):
            return cmd[i + 1]
    exe = [Path(a).name for a in cmd if not a.startswith("-")]
    return " ".join(exe[:3]) or p.name()


def find_launcher() -> int:
    best = None
    for p in psutil.process_iter(["pid", "cmdline", "create_time"]):
        cmd = p.info["cmdline"] or []
        if any(Path(a).name == "morvarid" for a in cmd[:2]) and "launch" in cmd:
            if best is None or p.info["create_time"] > best.info["create_time"]:
                best = p
    if best is None:
        raise SystemExit("no running `morvarid launch` found; give --pid")
    return best.pid


def watch(args) -> int:
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    pid = args.pid or find_launcher()
    root = psutil.Process(pid)
    rclpy.init()
    node = rclpy.create_node("rss_watch")
    sim = {"t": float("nan")}

    def on_clock(m):
        sim["t"] = m.clock.sec + 1e-9 * m.clock.nanosec

    node.create_subscription(
        Clock, "clock", on_clock, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    t0 = time.monotonic()
    with open(args.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["wall_s", "sim_s", "pid", "process", "rss_mb"])
        next_t = 0.0
        while root.is_running() and root.status() != psutil.STATUS_ZOMBIE:
            rclpy.spin_once(node, timeout_sec=0.2)
            now = time.monotonic() - t0
            if now < next_t:
                continue
            next_t = now + args.interval
            for p in [root] + root.children(recursive=True):
                try:
                    rss = p.memory_info().rss / 1e6
                except psutil.Error:
                    continue
                w.writerow([f"{now:.1f}", f"{sim['t']:.1f}", p.pid, process_name(p), f"{rss:.1f}"])
            f.flush()
    node.destroy_node()
    rclpy.shutdown()
    return 0


def report(path: str, after_s: float) -> int:
    rows: dict[tuple[int, str], list[tuple[float, float]]] = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["sim_s"] == "nan":
                continue
            rows.setdefault((int(r["pid"]), r["process"]), []).append(
                (float(r["sim_s"]), float(r["rss_mb"]))
            )
    worst = 0.0
    print(
        f"{'process':>28s} {'pid':>7s} | RSS at {after_s / 60:.0f} min | max after | ratio | last sim s"
    )
    for (pid, name), pts in sorted(rows.items(), key=lambda kv: kv[0][1]):
        pts.sort()
        base = [m for t, m in pts if t >= after_s]
        if not base:
            continue
        ratio = max(base) / base[0]
        worst = max(worst, ratio)
        print(
            f"{name[:28]:>28s} {pid:7d} | {base[0]:9.1f} MB | {max(base):6.1f} MB | {ratio:5.3f} | {pts[-1][0]:.0f}"
        )
    print(f"largest growth after {after_s:.0f} s of sim time: {100 * (worst - 1):.1f} %")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pid", type=int, help="the launcher's pid (default: the newest)")
    ap.add_argument("--domain-id", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", 0)))
    ap.add_argument("--interval", type=float, default=30.0, help="wall s between samples")
    ap.add_argument("--out", default="rss.csv")
    ap.add_argument("--report", metavar="CSV", help="read a CSV back and print the growth")
    ap.add_argument("--after", type=float, default=600.0, help="sim s: the flat part's start")
    args = ap.parse_args()
    if args.report:
        return report(args.report, args.after)
    return watch(args)


if __name__ == "__main__":
    sys.exit(main())
