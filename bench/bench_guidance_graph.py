"""Guidance through the real node graph, default settings, over seeds (simulated).

Runs ``morvarid launch sim --guidance LAW --current E,N --misalignment DEG --seed S
--speedup X`` (every node with its shipped defaults: the EKF as ``ekf.yaml`` sets it)
for each law and seed, then reads each run's bag and prints per line what issue 12
asks for: the estimate's cross-track RMSE (what the guidance saw), the true RMSE and
mean (port frame, Table 3's convention, and the fixed-frame mean, + North), the EKF's
horizontal position error RMS and the raw GNSS fixes' scatter about the truth in the
same run (their ratio), the mean of the raw fixes' error over the run (the receiver's
slow bias, which no filter can see), and each law's worst line against search_ball's
(the paper's law) over the same seeds.

A run directory that already holds a finished bag is analysed again, not re-run
(``--reuse``), so that a long batch can be split over several invocations.

    nice -n 10 .venv/bin/python bench/bench_guidance_graph.py --laws ilos,alos,search_ball \\
        --seeds 1-10 --current 0,0.2 --misalignment 2 --speedup 5 --domain-id 141 \\
        --runs /tmp/graph-runs
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pymap3d
from morvarid_report.report import analyse, fixed_sign, load_run

from morvarid_bag import bag as bagmod

DATUM = (36.856451, 53.369, 0.0)  # the sim profile's map origin (ekf.yaml, sim_hull.yaml)


def seeds_arg(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def run_graph(run_dir: Path, law: str, seed: int, args) -> float:
    """One ``morvarid launch sim`` run; returns its wall-clock seconds.

    A run whose graph died (exit 3) is started again, up to ``--retries`` times, and
    said so: on this loaded machine the container has been seen to die at start-up in
    rclpy's EventsExecutor (``InvalidHandle: cannot use Destroyable``, issue 21's
    area), which has nothing to do with what this bench measures."""
    exe = Path(sys.executable).with_name("morvarid")
    cmd = [str(exe), "launch", "sim", "--guidance", law, "--seed", str(seed)]
    cmd += ["--current", args.current, "--misalignment", str(args.misalignment)]
    cmd += ["--speedup", str(args.speedup), "--domain-id", str(args.domain_id)]
    cmd += ["--shore-port", str(args.shore_port), "--no-status", "--run-dir", str(run_dir)]
    for s in args.set or []:
        cmd += ["--set", s]
    if args.thrust == "topics":  # the mixer's topics straight into the simulator (issue 20)
        cmd += ["--without", "motor_board", "--set", "sim_hull.thrust_source=topics"]
    log_path = run_dir.parent / (run_dir.name + ".log")
    for attempt in range(args.retries + 1):
        if run_dir.exists():
            subprocess.call(["rm", "-rf", str(run_dir)])
        c0 = time.perf_counter()
        with open(log_path, "w") as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
        if rc == 0:
            return time.perf_counter() - c0
        print(f"[{run_dir.name}: morvarid launch exited {rc} (attempt {attempt + 1})]", flush=True)
        if rc != 3:
            break
    raise RuntimeError(f"{' '.join(cmd)} exited {rc} (log {log_path})")


def raw_fixes(bag: Path, truth) -> dict:
    """Raw GNSS fixes against the truth at their stamps: scatter and mean error."""
    rows = []
    with bagmod.BagReader(bag) as rd:
        top = rd.find("gnss/fix")
        for _, _, raw in rd.messages({top: "fix"}):
            m = rd.decode(top, raw)
            t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            e, n, _ = pymap3d.geodetic2enu(m.latitude, m.longitude, m.altitude, *DATUM)
            rows.append((t, e, n))
    f = np.array(rows)
    f = f[(f[:, 0] >= truth.t[0]) & (f[:, 0] <= truth.t[-1])]
    de = f[:, 1] - np.interp(f[:, 0], truth.t, truth.x)
    dn = f[:, 2] - np.interp(f[:, 0], truth.t, truth.y)
    return {
        "rms": float(math.sqrt(np.mean(de * de + dn * dn))),
        "mean_e": float(de.mean()),
        "mean_n": float(dn.mean()),
        "n": int(f.shape[0]),
    }


def analyse_run(run_dir: Path) -> dict:
    bag = run_dir / "bag"
    rep = analyse(load_run(bag))
    raw = raw_fixes(bag, rep.run.truth)
    lines = []
    for ln in rep.lines:
        lines.append(
            {
                "dir": ln.direction,
                "est_rmse": ln.estimate.rmse,
                "true_rmse": ln.truth.rmse,
                "true_mean": ln.truth.mean,
                "fixed_mean": ln.truth.mean * fixed_sign(rep.run.lines, rep.run.lines[ln.index]),
            }
        )
    # the EKF's error with the run's mean raw-fix error (the receiver's slow bias, which
    # no filter can see) taken out: what the filter itself adds
    est, tr = rep.run.est, rep.run.truth
    sel = (est.t >= tr.t[0] + 30.0) & (est.t <= tr.t[-1])
    de = est.x[sel] - np.interp(est.t[sel], tr.t, tr.x) - raw["mean_e"]
    dn = est.y[sel] - np.interp(est.t[sel], tr.t, tr.y) - raw["mean_n"]
    return {
        "lines": lines,
        "ekf_pos_rms": rep.position_error.rms,
        "ekf_pos_rms_unbiased": float(math.sqrt(np.mean(de * de + dn * dn))),
        "raw": raw,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--laws", default="ilos,alos,search_ball")
    ap.add_argument("--seeds", default="1-10", help="e.g. 1-10 or 1,3,5")
    ap.add_argument("--current", default="0,0.2", help="E,N m/s")
    ap.add_argument("--misalignment", type=float, default=2.0, help="deg")
    ap.add_argument("--speedup", type=float, default=5.0)
    ap.add_argument("--domain-id", type=int, default=140)
    ap.add_argument("--shore-port", type=int, default=17140)
    ap.add_argument("--set", action="append", help="passed on to morvarid launch (not default!)")
    ap.add_argument(
        "--thrust",
        choices=("board", "topics"),
        default="board",
        help="the sim profile's path through the simulated motor board, or the topics",
    )
    ap.add_argument("--runs", default="runs/bench-guidance-graph", help="run directories here")
    ap.add_argument("--reuse", action="store_true", help="analyse finished runs again")
    ap.add_argument("--retries", type=int, default=3, help="re-runs of a graph that died")
    ap.add_argument("--analyse-only", action="store_true", help="no new runs")
    ap.add_argument("--json", help="write the numbers here")
    ap.add_argument("--markdown", action="store_true", help="also print a markdown table")
    args = ap.parse_args()
    laws = args.laws.split(",")
    seeds = seeds_arg(args.seeds)
    root = Path(args.runs)
    root.mkdir(parents=True, exist_ok=True)
    tag = f"c{args.current.replace(',', '_')}_m{args.misalignment:g}"
    if args.thrust == "topics":
        tag += "_topics"
    results: dict = {}
    for seed in seeds:
        for law in laws:
            d = root / f"{law}_{tag}_s{seed}"
            res = d / "launch_result.txt"
            done = res.exists() and res.read_text().startswith("exit 0")
            if not done and args.analyse_only:
                continue
            if not (done and (args.reuse or args.analyse_only)):  # analyse-only never runs
                try:
                    wall = run_graph(d, law, seed, args)
                except RuntimeError as exc:
                    print(f"[{d.name}: FAILED: {exc}]", flush=True)
                    continue
                print(f"[ran {d.name}: {wall:.0f} s wall]", flush=True)
            try:
                results[(law, seed)] = analyse_run(d)
            except Exception as exc:  # a broken run is reported, not hidden
                print(f"[{d.name}: cannot analyse: {exc}]", flush=True)
    print(
        f"\nSIMULATED runs through the real graph (morvarid launch sim, default settings), "
        f"current {args.current} m/s, misalignment {args.misalignment:g} deg, speedup "
        f"{args.speedup:g}" + (f", --set {args.set}" if args.set else "")
    )
    print(
        f"{'law':>11s} {'seed':>4s} | {'est RMSE per line':>20s} | {'true RMSE':>20s} | "
        f"{'true mean (port)':>23s} | {'fixed mean +N':>23s} | EKF pos / raw = ratio | "
        "raw mean E,N | EKF pos without it"
    )
    for law in laws:
        for seed in seeds:
            r = results.get((law, seed))
            if r is None:
                continue
            ls = r["lines"]
            raw = r["raw"]
            print(
                f"{law:>11s} {seed:4d} | "
                + " ".join(f"{x['est_rmse']:6.3f}" for x in ls)
                + " | "
                + " ".join(f"{x['true_rmse']:6.3f}" for x in ls)
                + " | "
                + " ".join(f"{x['true_mean']:+7.3f}" for x in ls)
                + " | "
                + " ".join(f"{x['fixed_mean']:+7.3f}" for x in ls)
                + f" | {r['ekf_pos_rms']:.3f} / {raw['rms']:.3f} = "
                f"{r['ekf_pos_rms'] / raw['rms']:.2f} | {raw['mean_e']:+.2f},{raw['mean_n']:+.2f}"
                f" | {r['ekf_pos_rms_unbiased']:.3f}"
            )
    print("\nsummary over the seeds (worst line of each run)")
    worst = {
        law: [
            max(x["true_rmse"] for x in results[(law, s)]["lines"])
            for s in seeds
            if (law, s) in results
        ]
        for law in laws
    }
    for law in laws:
        rs = [results[(law, s)] for s in seeds if (law, s) in results]
        if not rs:
            continue
        est = max(x["est_rmse"] for r in rs for x in r["lines"])
        ratio = max(r["ekf_pos_rms"] / r["raw"]["rms"] for r in rs)
        line = (
            f"  {law:11s} {len(rs)} runs: worst est RMSE {est:.3f}, worst true RMSE "
            f"{max(worst[law]):.3f} (mean of worst lines {np.mean(worst[law]):.3f}), worst "
            f"EKF/raw {ratio:.2f}"
        )
        if "search_ball" in worst and worst["search_ball"] and law != "search_ball":
            common = [s for s in seeds if (law, s) in results and ("search_ball", s) in results]
            if common:
                a = np.mean(
                    [max(x["true_rmse"] for x in results[(law, s)]["lines"]) for s in common]
                )
                b = np.mean(
                    [
                        max(x["true_rmse"] for x in results[("search_ball", s)]["lines"])
                        for s in common
                    ]
                )
                line += f", {a / b:.2f}x search_ball's worst line (mean over {len(common)} common seeds)"
        print(line)
    if args.markdown:
        print(
            "\n| law | seed | estimate RMSE | true RMSE | true mean (port) | true mean (+N) "
            "| EKF pos RMS / raw fixes | raw fixes' mean E, N |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for law in laws:
            for seed in seeds:
                r = results.get((law, seed))
                if r is None:
                    continue
                ls = r["lines"]
                raw = r["raw"]

                def col(key, fmt="{:.2f}", ls=ls):
                    return " / ".join(fmt.format(x[key]) for x in ls)

                print(
                    f"| {law} | {seed} | {col('est_rmse')} | {col('true_rmse')} | "
                    f"{col('true_mean', '{:+.2f}')} | {col('fixed_mean', '{:+.2f}')} | "
                    f"{r['ekf_pos_rms']:.2f} / {raw['rms']:.2f} = "
                    f"{r['ekf_pos_rms'] / raw['rms']:.2f}x | "
                    f"{raw['mean_e']:+.2f}, {raw['mean_n']:+.2f} |"
                )
    if args.json:
        Path(args.json).write_text(
            json.dumps({f"{k[0]}:{k[1]}": v for k, v in results.items()}, indent=1)
        )
    return 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(main())
