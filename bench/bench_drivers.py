"""Benchmark of the morvarid_drivers serial drivers.

1. Throughput on one core: GGA sentences per second through the whole pure path
   (``DriverCore.feed``: framing + checksum + pynmea2 parse + mapping to ``GnssFix``),
   fed in 4 KiB chunks and one line per chunk, against bare ``pynmea2.parse`` of the
   same sentences in the same run (the ratio is the number to watch; target >= 20,000
   GGA/s for the driver path).
2. CPU share of real driver processes at the boat's nominal rates: ``gnss_node``
   (GGA + RMC + VTG + GST at 5 Hz) and ``imu_node`` ($VNYMR at 50 Hz) read a pty this
   script writes, for ``--seconds``; the process CPU time over that window (psutil,
   after start-up) divided by the wall time is its share of one core.

    .venv/bin/python bench/bench_drivers.py [--n 20000] [--seconds 20] [--skip-cpu]
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
import tty

import pynmea2
from morvarid_drivers.core import DriverCore
from morvarid_drivers.framing import with_checksum
from morvarid_drivers.gnss import SUPPORTED, GnssConfig, GnssFix, GnssMapper


def gga_lines(n: int) -> list[str]:
    out = []
    for k in range(n):
        tod = 8 * 3600 + 0.2 * k
        h, rem = divmod(tod, 3600)
        m, s = divmod(rem, 60)
        lon = 22.14 + 1e-5 * k
        out.append(
            with_checksum(
                f"GPGGA,{int(h):02d}{int(m):02d}{s:05.2f},3651.38706,N,053{lon:08.5f},E,"
                f"1,10,0.9,0.00,M,0.0,M,,"
            )
        )
    return out


def best_of(fn, repeats: int = 3) -> float:
    """Smallest CPU time (s) of ``repeats`` runs of ``fn``."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def throughput(n: int) -> None:
    lines = gga_lines(n)
    stream = "".join(line + "\r\n" for line in lines).encode()
    per_line = [(line + "\r\n").encode() for line in lines]
    cfg = GnssConfig()

    def bare():
        for line in lines:
            pynmea2.parse(line)

    def driver(chunks):
        def run():
            core = DriverCore(GnssMapper(cfg), SUPPORTED, cfg)
            fixes = 0
            for c in chunks:
                fixes += sum(isinstance(o, GnssFix) for o in core.feed(c, 0.0)[1])
            assert fixes == n, (fixes, n)

        return run

    chunks_4k = [stream[i : i + 4096] for i in range(0, len(stream), 4096)]
    t_bare = best_of(bare)
    t_4k = best_of(driver(chunks_4k))
    t_line = best_of(driver(per_line))
    print(f"throughput, {n} GGA sentences, best of 3, CPU time on one core:")
    print(f"  bare pynmea2.parse          {n / t_bare:10.0f} sentences/s")
    print(
        f"  driver path, 4 KiB chunks   {n / t_4k:10.0f} sentences/s"
        f"  ({t_4k / t_bare:.2f}x the time of bare pynmea2)"
    )
    print(
        f"  driver path, line chunks    {n / t_line:10.0f} sentences/s"
        f"  ({t_line / t_bare:.2f}x the time of bare pynmea2)"
    )
    target = 20000
    verdict = "meets" if n / t_line >= target else "MISSES"
    print(f"  target {target}/s for GGA: {verdict} it (line chunks, the slower case)")


def cpu_share(seconds: float) -> None:
    import subprocess

    import psutil
    from morvarid_common.testing import allocate_domain_id

    tmp = tempfile.mkdtemp(prefix="bench-drivers-")
    lease = allocate_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), PYTHONUNBUFFERED="1")
    bindir = os.path.dirname(sys.executable)
    procs = []
    try:
        gnss_fd, gnss_link = open_pty(tmp, "gnss")
        imu_fd, imu_link = open_pty(tmp, "imu")
        for exe, link in (("gnss_node", gnss_link), ("imu_node", imu_link)):
            log = open(os.path.join(tmp, exe + ".log"), "wb")  # noqa: SIM115
            p = subprocess.Popen(
                [os.path.join(bindir, exe), "--ros-args", "-p", f"port:={link}"],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=env,
                start_new_session=True,
            )
            procs.append((exe, p, log))
        counts, stop_listener = listen(lease.domain_id)
        time.sleep(3.0)  # start-up (imports, DDS discovery) is not the steady state
        ps = {exe: psutil.Process(p.pid) for exe, p, _ in procs}
        cpu0 = {exe: sum(pp.cpu_times()[:2]) for exe, pp in ps.items()}
        w0 = time.monotonic()
        k = 0
        gnss_epoch = [
            "GPGGA,{t},3651.38706,N,05322.14000,E,1,10,0.9,0.00,M,0.0,M,,",
            "GPRMC,{t},A,3651.38706,N,05322.14000,E,1.944,90.0,150618,5.3,E,A",
            "GPVTG,90.0,T,84.7,M,1.944,N,3.600,K,A",
            "GPGST,{t},0.9,0.73,0.73,0.0,0.73,0.73,1.50",
        ]
        vn = with_checksum(
            "VNYMR,+010.000,-001.500,+002.000,+0.2659,-0.0469,+0.3850,"
            "+0.257,-0.342,-9.797,+0.00349,-0.00012,+0.00698"
        )
        while time.monotonic() - w0 < seconds:
            target = w0 + k * 0.02
            delay = target - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            os.write(imu_fd, (vn + "\r\n").encode())
            if k % 10 == 0:
                tod = 8 * 3600 + 0.02 * k
                h, rem = divmod(tod, 3600)
                m, s = divmod(rem, 60)
                t = f"{int(h):02d}{int(m):02d}{s:05.2f}"
                data = "".join(with_checksum(x.format(t=t)) + "\r\n" for x in gnss_epoch)
                os.write(gnss_fd, data.encode())
            k += 1
        wall = time.monotonic() - w0
        print(f"CPU share at nominal rates over {wall:.1f} s (one core = 100 %):")
        for exe, pp in ps.items():
            used = sum(pp.cpu_times()[:2]) - cpu0[exe]
            rss = pp.memory_info().rss / 2**20
            print(f"  {exe:10s} {100 * used / wall:5.1f} %   RSS {rss:.0f} MB")
        time.sleep(0.5)
        stop_listener()
        print(
            f"  (written: {(k + 9) // 10} GNSS epochs, {k} $VNYMR; received by a listener: "
            f"gnss/fix {counts['gnss/fix']}, imu/data {counts['imu/data']})"
        )
    finally:
        for _exe, p, log in procs:
            try:
                os.killpg(p.pid, 2)
                p.wait(timeout=5)
            except Exception:
                os.killpg(p.pid, 9)
                p.wait()
            log.close()
        lease.close()
        shutil.rmtree(tmp, ignore_errors=True)


def listen(domain_id: int):
    """Count gnss/fix and imu/data in this process (proof that the drivers work)."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu, NavSatFix

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = rclpy.create_node("bench_listener", context=ctx)
    counts = {"gnss/fix": 0, "imu/data": 0}

    def counter(topic):
        def cb(_msg):
            counts[topic] += 1

        return cb

    node.create_subscription(NavSatFix, "gnss/fix", counter("gnss/fix"), qos_profile_sensor_data)
    node.create_subscription(Imu, "imu/data", counter("imu/data"), qos_profile_sensor_data)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    done = threading.Event()

    def spin():
        while not done.is_set():
            ex.spin_once(timeout_sec=0.1)

    th = threading.Thread(target=spin, daemon=True)
    th.start()

    def stop():
        done.set()
        th.join(2.0)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)

    return counts, stop


def open_pty(tmp: str, name: str) -> tuple[int, str]:
    master, slave = os.openpty()
    tty.setraw(slave)
    link = os.path.join(tmp, name)
    os.symlink(os.ttyname(slave), link)
    return master, link


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=20000, help="GGA sentences for the throughput run")
    ap.add_argument("--seconds", type=float, default=20.0, help="CPU share window, s")
    ap.add_argument("--skip-cpu", action="store_true", help="throughput only")
    args = ap.parse_args()
    throughput(args.n)
    if not args.skip_cpu:
        cpu_share(args.seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
