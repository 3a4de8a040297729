"""Report speed on a one-hour (simulated) bag against a plain rosbags read-all loop.

    .venv/bin/python bench/bench_report.py [--hours 1.0] [--bag DIR] [--repeat 2]

Writes (once; reused when ``--bag`` exists) a synthetic survey bag of ``--hours`` of
sim time with the contract's topic mix: odometry/filtered and sim/ground_truth at
20 Hz, thrusters and wrench at 10 Hz, imu/data and imu/raw at 50 Hz, compass/nmea at
10 Hz, gnss fix/vel at 5 Hz with 4 NMEA sentences per fix, three sonars at 5 Hz with
their sentences, plan and path. Then, in the same run, best of ``--repeat``:

- baseline: ``rosbags.highlevel.AnyReader`` reading every message and deserialising it
  (what a user's own script would do);
- report: ``report.load_run`` + ``report.analyse`` (the table of ``morvarid report``).

Prints both wall times, the message counts and the ratio baseline / report.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from morvarid_bag import bag, synthetic
from morvarid_report import report


def make_bag(path: Path, hours: float) -> None:
    per_line = 150.0 / 1.1 + math.pi * 12.5 / 1.1  # s per line plus turn
    n_lines = max(1, int(math.ceil(hours * 3600.0 / per_line)))
    t = time.perf_counter()
    info = synthetic.write_survey_bag(path, n_lines=n_lines, rate=20.0, sensors=True)
    print(f"wrote {path}: {n_lines} lines, {info['messages']} messages "
          f"in {time.perf_counter() - t:.1f} s")  # fmt: skip


def baseline(path: Path) -> int:
    from rosbags.highlevel import AnyReader

    n = 0
    with AnyReader([path], default_typestore=bag.typestore()) as r:
        for conn, _, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
            n += 1
    return n


def run_report(path: Path) -> int:
    rep = report.analyse(report.load_run(path))
    return sum(ln.estimate.n for ln in rep.lines)


def best(fn, path: Path, repeat: int) -> tuple[float, int]:
    times = []
    out = 0
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn(path)
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--bag", type=Path, default=None, help="reuse/keep the bag here")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    tmp = None
    path = args.bag
    if path is None:
        tmp = tempfile.TemporaryDirectory(prefix="morvarid-bench-")
        path = Path(tmp.name) / "report_bench"
    if not (path / bag.METADATA_FILE).exists():
        make_bag(path, args.hours)
    with bag.BagReader(path) as r:
        total = sum(r.counts.values())
        dur = r.duration_ns * 1e-9
        size = sum(f.stat().st_size for f in path.glob("*.mcap"))
    print(f"bag: {dur / 3600:.2f} h of sim time, {total} messages, {size / 2**20:.1f} MiB")
    t_base, n_base = best(baseline, path, args.repeat)
    t_rep, n_used = best(run_report, path, args.repeat)
    print(f"baseline rosbags AnyReader read+deserialize all: {t_base:.2f} s "
          f"({n_base} messages, {n_base / t_base:,.0f} msg/s)")  # fmt: skip
    print(f"morvarid report (load_run + analyse): {t_rep:.2f} s ({n_used} line samples used)")
    print(f"ratio baseline / report: {t_base / t_rep:.2f}x")
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
