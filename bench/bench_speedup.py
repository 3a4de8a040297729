"""Same seed, any speed-up: per-line statistics of one survey at 1x (twice), 2x, 4x, 8x, as fast as possible, and beside a CPU hog.

The simulator's lockstep (morvarid_sim.lockstep) holds sim time after each GNSS fix
until the control chain has answered it, so a machine that cannot keep up makes the run
slower, not different. This bench runs the seeded survey ``bench/data/survey_2lines.yaml``
(two 60 m lines, simulated) through the real graph (``morvarid launch sim``, default
settings) at each speed-up, reads each bag with ``morvarid report --json`` and prints per
line the true cross-track RMSE (and SD, mean), the speed-up reached (sim s / wall s from
the guidance's progress stamps), and the largest per-line difference from the first
real-time run against the spread of the two real-time runs (the verdict: within it, or
within ``--floor`` m when the two real-time runs happen to agree more closely).

Extra rows: ``hog`` runs at 8x with ``--hog N`` busy processes beside it; ``hog-free``
is the same with the lockstep off (``sim_hull.lockstep:=false``), the behaviour before.

    .venv/bin/python bench/bench_speedup.py [--speedups 2,4,8,0] [--hog 2] [--seed 7]
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MORVARID = str(ROOT / ".venv" / "bin" / "morvarid")
DATA = ROOT / "bench" / "data"
STATS = ("rmse", "sd", "mean")


def _burn(stop) -> None:  # a CPU hog: one busy core
    x = 0
    while not stop.is_set():
        for _ in range(10000):
            x = (x * 1103515245 + 12345) & 0xFFFFFFFF


def run_survey(speedup: float, seed: int, mission: Path, extra: list[str], domain: int) -> dict:
    run_dir = Path(tempfile.mkdtemp(prefix=f"morvarid-bench-speedup-x{speedup:g}-")) / "run"
    cap = 120.0 + 900.0 / (speedup if speedup > 0 else 4.0)
    args = [MORVARID, "launch", "sim", "--mission", str(mission), "--speedup", str(speedup)]
    args += ["--set", f"sim_hull.noise_seed={seed}", "--set", f"sim_hull.env_seed={seed}"]
    args += ["--duration", f"{cap:.0f}", "--run-dir", str(run_dir), "--domain-id", str(domain)]
    args += ["--shore-port", "0"]  # any free port: other runs may share the machine
    args += extra
    t0 = time.monotonic()
    proc = subprocess.run(args, capture_output=True, text=True, timeout=cap + 120)
    wall = time.monotonic() - t0
    res_file = run_dir / "launch_result.txt"
    result = res_file.read_text().strip() if res_file.exists() else proc.stderr[-300:]
    # the speed-up reached: sim time over wall time between the first and last status
    # lines that carry both (the guidance's progress stamps)
    pts = []
    for line in proc.stderr.splitlines():
        if "| sim " in line and "wall" in line:
            try:
                w = float(line.split("wall", 1)[1].split("s", 1)[0])
                s = float(line.split("| sim", 1)[1].split("s", 1)[0])
            except ValueError:
                continue
            if s > 0:
                pts.append((w, s))
    ratio = (pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0]) if len(pts) > 2 else math.nan
    rep = subprocess.run(
        [MORVARID, "report", str(run_dir / "bag"), "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    lines = json.loads(rep.stdout) if rep.returncode == 0 else []
    truth = {ln["number"]: ln["truth"] for ln in lines if ln.get("truth")}
    return {
        "speedup": speedup,
        "ratio": ratio,
        "wall": wall,
        "completed": proc.returncode == 0 and "guidance finished" in result,
        "result": result,
        "truth": truth,
        "warned": "below the" in proc.stderr,
        "run_dir": str(run_dir),
    }


def max_diff(a: dict, b: dict) -> float:
    if set(a) != set(b) or not a:
        return math.inf
    return max(abs(a[n][k] - b[n][k]) for n in a for k in STATS)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedups", default="2,4,8,0", help="0 = as fast as possible")
    ap.add_argument(
        "--rows",
        default="",
        help="instead of the full table, these rows: e.g. 8,8hog,8off (off: lockstep off, "
        "with the hog); the per-line numbers are printed, no reference pair",
    )
    ap.add_argument("--hog", type=int, default=2, help="busy processes beside the hog rows")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--floor", type=float, default=0.02, help="m, least tolerance")
    ap.add_argument("--domain-id", type=int, default=132)
    ap.add_argument("--mission", default=str(DATA / "survey_2lines.yaml"))
    args = ap.parse_args()
    mission = Path(args.mission)
    plan = [("x1", 1.0, [], 0), ("x1 again", 1.0, [], 0)]
    plan += [
        (f"x{x:g}" if x > 0 else "max", x, [], 0) for x in map(float, args.speedups.split(","))
    ]
    plan += [("x8 + hog", 8.0, [], args.hog)]
    plan += [("x8 + hog, lockstep off", 8.0, ["--set", "sim_hull.lockstep=false"], args.hog)]
    if args.rows:
        plan = []
        for row in args.rows.split(","):
            x = float(row.rstrip("hogf").rstrip("of") or 0)
            off = row.endswith("off")
            hogs = args.hog if row.endswith(("hog", "off")) else 0
            extra = ["--set", "sim_hull.lockstep=false"] if off else []
            label = f"x{x:g}" + (" + hog" if hogs else "") + (", lockstep off" if off else "")
            plan.append((label, x, extra, hogs))
    print(
        f"seeded survey {mission.name} (simulated), seed {args.seed}, real graph with default "
        f"settings; load average at start {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    runs = []
    for label, x, extra, hogs in plan:
        stop = mp.Event()
        procs = [mp.Process(target=_burn, args=(stop,), daemon=True) for _ in range(hogs)]
        for p in procs:
            p.start()
        try:
            r = run_survey(x, args.seed, mission, extra, args.domain_id)
        finally:
            stop.set()
            for p in procs:
                p.join(5)
        r["label"] = label
        runs.append(r)
        ref = runs[0]["truth"]
        r["diff"] = max_diff(r["truth"], ref) if len(runs) > 1 else 0.0
        per_line = ", ".join(
            f"L{n} rmse {st['rmse']:.3f} sd {st['sd']:.3f} mean {st['mean']:+.3f}"
            for n, st in sorted(r["truth"].items())
        )
        print(
            f"{label:<24} reached {r['ratio']:5.2f}x wall {r['wall']:6.1f} s "
            f"{'completed' if r['completed'] else 'NOT completed: ' + r['result'][:120]}"
            f"{' (launcher warned: below the asked speed-up)' if r['warned'] else ''}; "
            f"max |diff| vs x1: {r['diff']:.3f} m; {per_line or 'no lines'}",
            flush=True,
        )
    if args.rows or len(runs) < 2:
        return 0
    spread = runs[1]["diff"]
    tol = max(spread, args.floor)
    print(
        f"\nreal-time repeat spread (same seed): {spread:.3f} m; tolerance "
        f"max(spread, {args.floor:g} m) = {tol:.3f} m on each line's RMSE, SD and mean"
    )
    ok = True
    for r in runs[2:]:
        within = r["diff"] <= tol
        ratio = r["diff"] / spread if spread > 0 else math.inf
        ok &= within or "lockstep off" in r["label"]
        print(
            f"{r['label']:<24} max |diff| {r['diff']:.3f} m = {ratio:5.2f} x the real-time "
            f"spread: {'within' if within else 'OUTSIDE'}"
        )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
