"""Benchmark of the morvarid_guidance laws on the paper's Caspian field mission (simulated).

For each algorithm (search_ball, los, ilos, alos) the pure closed loop
(``morvarid_guidance.closed_loop``: planner + guidance + mixer + the 3-DOF hull
simulator) runs the field mission (three 150 m lines 25 m apart, 1.1 m/s) with the
guidance fed by the REAL estimator (``morvarid_ekf.in_loop.LoopEstimator``: the EKF
with its default configuration, fed simulated GNSS, compass and IMU with the errors of
``sim_hull_node``: GNSS 0.7 m white plus a 0.2 m / 600 s bias per axis), as the graph
runs it. Beside it, labelled "truth-fed", the same loop fed the simulator's true state
(what this bench printed before the estimator was in the loop).

Default: calm water and a 0.2 m/s current across the lines (toward the North, the
scenario of issue 12: ``--current 0,0.2 --misalignment 2``) plus 2 deg of thruster
misalignment, over ``--seeds`` seeds (sensor noise and GNSS bias draws). Per law and
line: the true cross-track RMSE (mean and worst over the seeds), the estimate's RMSE
(what the guidance saw), the true mean in the fixed frame (+ North; the port-frame mean
of Table 3 flips sign with the direction of travel when the offset is earth-fixed),
the EKF's horizontal position error RMS and that of the raw fixes in the same runs
(their ratio), and the law's worst RMSE as a ratio of search_ball's (the paper's law)
in the same conditions.

``--sweep``: the grid of issue 12: the four laws, currents 0, 0.1, 0.2, 0.3 m/s across
(North) and along (East) the lines, misalignment 0 and 2 deg, ``--seeds`` seeds each,
one row per condition and law (in ``--jobs`` processes).

    .venv/bin/python bench/bench_guidance.py [--seeds 5] [--jobs 2] [--sweep] [--no-truth]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np
from morvarid_ekf.scenario import ALGORITHMS, Scenario, run_scenario


def plan():
    return Scenario().plan()  # the field mission


def run_one(job: tuple) -> dict:
    """One closed-loop run (``morvarid_ekf.scenario``); ``job`` = (alg, current E,
    current N, misalignment deg, seed, truth_fed). Returns per-line numbers."""
    alg, ce, cn, mis, seed, truth_fed = job
    sc = Scenario(alg, ce, cn, mis, seed, estimator=not truth_fed)
    return {"job": job, **run_scenario(sc)}


def run_all(jobs: list, n_proc: int) -> list[dict]:
    if n_proc <= 1:
        return [run_one(j) for j in jobs]
    with mp.get_context("fork").Pool(n_proc) as pool:
        return pool.map(run_one, jobs, chunksize=1)


def _fmt(xs, f="{:.3f}") -> str:
    return " / ".join(f.format(x) for x in xs)


def scenario_table(name: str, res: dict, truth: dict | None, seeds: list[int]) -> None:
    """Per-law, per-line table of one scenario (``res[alg]`` = list over seeds)."""
    print(f"\n=== {name} (simulated; {len(seeds)} seeds: {seeds[0]}..{seeds[-1]})")
    print(
        "EKF in the loop (default configuration, simulated sensor errors); per line "
        "1 / 2 / 3; RMSE mean [worst] over seeds, m"
    )
    sb_worst = max(max(r["true_rmse"]) for r in res["search_ball"])
    for alg in ALGORITHMS:
        rs = res[alg]
        tr = np.array([r["true_rmse"] for r in rs])
        er = np.array([r["est_rmse"] for r in rs])
        fm = np.array([r["fixed_mean"] for r in rs])
        ekf = np.array([r["ekf_pos"] for r in rs])
        raw = np.array([r["raw_pos"] for r in rs])
        worst = float(tr.max())
        print(
            f"  {alg:11s} true RMSE {_fmt(tr.mean(0))} [{_fmt(tr.max(0))}]  "
            f"estimate RMSE [{_fmt(er.max(0))}]  fixed-frame true mean (+N) "
            f"{_fmt(fm.mean(0), '{:+.3f}')} [|max| {np.abs(fm).max():.3f}]  "
            f"EKF pos RMS {ekf.mean():.3f} / raw fixes {raw.mean():.3f} = "
            f"{(ekf / raw).max():.2f}x (worst seed)  worst line {worst:.3f} = "
            f"{worst / sb_worst:.2f}x search_ball"
        )
    if truth:
        print("  truth-fed (guidance given the simulator's true state; not what the boat gets):")
        for alg in ALGORITHMS:
            r = truth[alg]
            print(
                f"  {alg:11s} true RMSE {_fmt(r['true_rmse'])}  port-frame mean "
                f"{_fmt(r['true_mean'], '{:+.3f}')}"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds per condition (1..N)")
    ap.add_argument("--jobs", type=int, default=2, help="processes")
    ap.add_argument("--sweep", action="store_true", help="the full grid of issue 12")
    ap.add_argument("--no-truth", action="store_true", help="leave out the truth-fed runs")
    ap.add_argument("--only-misaligned", action="store_true", help="sweep: only the 2 deg rows")
    args = ap.parse_args()
    seeds = list(range(1, args.seeds + 1))
    p = plan()
    print(f"simulated; field mission {len(p.lines)} lines, {p.length:.0f} m of path")
    c0 = time.perf_counter()
    if not args.sweep:
        scen = {
            "calm": (0.0, 0.0, 0.0),
            "current 0.2 m/s across (N) + 2 deg misalignment": (0.0, 0.2, 2.0),
        }
        jobs = [(a, *c, s, False) for c in scen.values() for a in ALGORITHMS for s in seeds]
        if not args.no_truth:
            jobs += [(a, *c, 0, True) for c in scen.values() for a in ALGORITHMS]
        out = run_all(jobs, args.jobs)
        for name, c in scen.items():
            res = {
                a: [o for o in out if o["job"][:4] == (a, *c) and not o["job"][5]]
                for a in ALGORITHMS
            }
            tr = {a: o for o in out for a in ALGORITHMS if o["job"][:4] == (a, *c) and o["job"][5]}
            scenario_table(name, res, tr or None, seeds)
    else:
        conds = [(0.0, 0.0)]
        for sp in (0.1, 0.2, 0.3):
            conds += [(0.0, sp), (sp, 0.0)]
        grid = [(ce, cn, mis) for ce, cn in conds for mis in (0.0, 2.0)]
        if args.only_misaligned:
            grid = [g for g in grid if g[2] > 0]
        print(
            f"\nsweep: EKF in the loop, {len(seeds)} seeds per row; worst line over the "
            "seeds (true RMSE, estimate RMSE, |fixed-frame true mean|), mean over seeds "
            "of the worst line, EKF position RMS / raw fixes (worst seed), worst true "
            "RMSE / search_ball's in the same condition",
            flush=True,
        )
        print(
            f"{'current':>16s} {'mis':>4s} {'law':>11s} {'true max':>8s} {'true avg':>8s} "
            f"{'est max':>8s} {'|mean|':>7s} {'EKF/raw':>7s} {'/sb':>5s}",
            flush=True,
        )
        out = []
        for ce, cn, mis in grid:  # one condition at a time: rows appear as they are done
            part = run_all(
                [(a, ce, cn, mis, s, False) for a in ALGORITHMS for s in seeds], args.jobs
            )
            out += part
            sel = {a: [o for o in part if o["job"][0] == a] for a in ALGORITHMS}
            sb = max(max(o["true_rmse"]) for o in sel["search_ball"])
            cur = "0" if ce == cn == 0 else (f"{cn:.1f} across" if cn else f"{ce:.1f} along")
            for a in ALGORITHMS:
                rs = sel[a]
                tr = np.array([o["true_rmse"] for o in rs])
                er = np.array([o["est_rmse"] for o in rs])
                fm = np.array([o["fixed_mean"] for o in rs])
                ratio = max(o["ekf_pos"] / o["raw_pos"] for o in rs)
                print(
                    f"{cur:>16s} {mis:4.0f} {a:>11s} {tr.max():8.3f} {tr.max(1).mean():8.3f} "
                    f"{er.max():8.3f} {np.abs(fm).max():7.3f} {ratio:7.2f} {tr.max() / sb:5.2f}",
                    flush=True,
                )
    walls = [o["wall"] for o in out]
    print(
        f"\n{len(out)} runs, {time.perf_counter() - c0:.0f} s wall in {args.jobs} processes "
        f"({np.mean(walls):.1f} s per run)"
    )


if __name__ == "__main__":
    main()
