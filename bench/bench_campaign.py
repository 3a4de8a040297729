"""Benchmark of morvarid_campaign's local process pool: throughput at 1 and 2 workers.

A grid sweep (simulated) of the four guidance laws x 4 currents across the lines x
``--misalignments`` x ``--replicates`` seeds (256 points by default), each point a short
closed-loop run (truth-fed, one ``--length`` m line: ~0.1-0.2 s on a quiet core; with
``--estimator`` the EKF is in the loop, ~1 s), is run by ``morvarid_campaign`` into a
fresh directory with ``--workers 1`` and then ``2`` (after one point in this process,
so that imports and compiled code are warm before the pool forks), alternated
``--rounds`` times so that both see the same drift of a shared machine's load. Prints
points/s of each run, the ratio of the best of each (target >= 1.8x on 2 free cores),
the workers' wall and CPU seconds per point (equal CPU per point at 1 and 2 workers:
the pool adds no work, and a wall ratio below 2 is cores taken by other work), the load
average (a ratio measured beside other work is low), and whether all the tables are
identical (their SHA-256 without the timing column).

    .venv/bin/python bench/bench_campaign.py [--replicates 4] [--rounds 2] [--length 30] [--estimator]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

from morvarid_campaign.cli import run_campaign
from morvarid_campaign.points import expand
from morvarid_campaign.spec import spec_from_dict
from morvarid_campaign.tasks import run_point
from morvarid_ekf.scenario import ALGORITHMS

TARGET = 1.8


def sweep(replicates: int, length: float, estimator: bool, misalignments: int) -> dict:
    return {
        "name": "bench_campaign",
        "seed": 19,
        "sweep": {
            "mode": "grid",
            "replicates": replicates,
            "parameters": {
                "algorithm": list(ALGORITHMS),
                "current_north": [0.0, 0.1, 0.2, 0.3],
                "misalignment_deg": [float(m) for m in range(misalignments)],
            },
            "fixed": {"estimator": estimator, "mission": None, "lines": 1, "length": length},
        },
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=4, help="seeds per grid cell")
    ap.add_argument("--rounds", type=int, default=2, help="1 and 2 workers alternated N times")
    ap.add_argument("--misalignments", type=int, default=4, help="0, 1, ... deg")
    ap.add_argument("--length", type=float, default=30.0, help="m, the one survey line")
    ap.add_argument("--estimator", action="store_true", help="the EKF in the loop (~10x slower)")
    args = ap.parse_args()
    spec = spec_from_dict(sweep(args.replicates, args.length, args.estimator, args.misalignments))
    points = expand(spec)
    print(
        f"simulated sweep: {len(points)} points (4 laws x 4 currents x {args.misalignments} "
        f"misalignments x {args.replicates} seeds), one {args.length:g} m line, "
        f"{'EKF in the loop' if args.estimator else 'truth-fed'}; {os.cpu_count()} CPUs"
    )
    warm = run_point(points[0].to_dict(), tempfile.gettempdir())
    assert warm["status"] == "ok", warm
    load0 = os.getloadavg()
    rates: dict[int, list[float]] = {1: [], 2: []}
    digests = set()
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):  # 1 and 2 workers alternated: both see the same drift
            for workers in (1, 2):
                r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
                c0 = time.perf_counter()
                out = Path(tmp) / f"r{k}w{workers}"
                s = run_campaign(spec, out, workers=workers, progress=False)
                wall = time.perf_counter() - c0
                r1 = resource.getrusage(resource.RUSAGE_CHILDREN)  # the pool's reaped workers
                cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
                assert s["complete"] and s["failed"] == 0, s["failures"][:3]
                rates[workers].append(len(points) / wall)
                digests.add(s["table_sha256"])
                print(
                    f"  round {k + 1} workers {workers}: {wall:6.1f} s wall, "
                    f"{rates[workers][-1]:6.2f} points/s ({s['point_wall_s_sum'] / len(points):.3f}"
                    f" s wall and {cpu / len(points):.3f} s CPU per point in the workers), "
                    f"load {os.getloadavg()[0]:.1f}",
                    flush=True,
                )
    load1 = os.getloadavg()
    ratio = max(rates[2]) / max(rates[1])
    print(
        f"throughput 2 workers / 1 worker, best of {args.rounds} rounds each: {ratio:.2f}x "
        f"(target >= {TARGET}x: {'met' if ratio >= TARGET else 'NOT met'}); per round "
        + ", ".join(f"{b / a:.2f}x" for a, b in zip(rates[1], rates[2], strict=True))
        + f"; all {2 * args.rounds} tables identical: {len(digests) == 1}"
    )
    print(
        "load average (1, 5, 15 min) before "
        + " ".join(f"{v:.2f}" for v in load0)
        + ", after "
        + " ".join(f"{v:.2f}" for v in load1)
    )


if __name__ == "__main__":
    main()
