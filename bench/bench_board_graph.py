"""The same simulated survey through the motor board and through the topics (issue 20).

Runs ``morvarid launch sim`` (default settings: guidance law, EKF, mission) for each seed
twice per thrust path: through the simulated motor board on its pty (the sim profile's
default, ``motor_board_node`` -> ``$PMRVC`` frames -> the simulator's board), and with the
board left out and the mixer's ``thrusters/{port,stbd}/thrust`` topics read by the
simulator (``--without motor_board --set sim_hull.thrust_source=topics``). Every run is
read from its bag by the per-line report. It prints per line the estimate and true
cross-track RMSE of each run, then the differences board - topics against the runs'
own spread (the same seed and path run twice), as a ratio.

    nice -n 10 .venv/bin/python bench/bench_board_graph.py --seeds 1-3 --repeats 2 \\
        --current 0,0.2 --misalignment 2 --domain-id 142 --runs /tmp/board-graph

Finished runs are analysed again, not re-run, with ``--reuse``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

import numpy as np

_spec = importlib.util.spec_from_file_location(
    "bench_guidance_graph", Path(__file__).with_name("bench_guidance_graph.py")
)
bgg = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bgg)

PATHS = ("board", "topics")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1-3")
    ap.add_argument("--repeats", type=int, default=2, help="runs of each seed and path")
    ap.add_argument("--law", default="alos", help="the guidance law (alos is the default)")
    ap.add_argument("--current", default="0,0.2", help="E,N m/s")
    ap.add_argument("--misalignment", type=float, default=2.0, help="deg")
    ap.add_argument("--speedup", type=float, default=0.0, help="0 = as fast as possible")
    ap.add_argument("--domain-id", type=int, default=142)
    ap.add_argument("--shore-port", type=int, default=0)
    ap.add_argument("--runs", default="runs/bench-board-graph")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--retries", type=int, default=2)
    ap.add_argument("--json", help="write every run's numbers here")
    args = ap.parse_args()
    args.set = []
    seeds = bgg.seeds_arg(args.seeds)
    root = Path(args.runs)
    root.mkdir(parents=True, exist_ok=True)
    res: dict[tuple[str, int, int], dict] = {}
    for seed in seeds:
        for rep in range(args.repeats):
            for path in PATHS:
                args.thrust = path
                d = root / f"{path}_s{seed}_r{rep}"
                done = (d / "launch_result.txt").exists() and (
                    d / "launch_result.txt"
                ).read_text().startswith("exit 0")
                if not (done and args.reuse):
                    try:
                        wall = bgg.run_graph(d, args.law, seed, args)
                    except RuntimeError as exc:
                        print(f"[{d.name}: FAILED: {exc}]", flush=True)
                        continue
                    print(f"[ran {d.name}: {wall:.0f} s wall]", flush=True)
                res[(path, seed, rep)] = bgg.analyse_run(d)

    print(
        f"\nSIMULATED survey through the real graph, law {args.law}, current {args.current} "
        f"m/s, misalignment {args.misalignment:g} deg, speed-up {args.speedup:g} (0 = fastest)"
    )
    print(f"{'path':>6s} {'seed':>4s} {'run':>3s} | {'est RMSE per line':>20s} | true RMSE")
    for (path, seed, rep), r in sorted(res.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        est = " ".join(f"{x['est_rmse']:6.3f}" for x in r["lines"])
        tru = " ".join(f"{x['true_rmse']:6.3f}" for x in r["lines"])
        print(f"{path:>6s} {seed:4d} {rep:3d} | {est:>20s} | {tru}")

    def per_line(path, seed, rep, key):
        r = res.get((path, seed, rep))
        return None if r is None else np.array([x[key] for x in r["lines"]])

    out = {}
    for key in ("est_rmse", "true_rmse"):
        between, within = [], []
        for seed in seeds:
            for rep in range(args.repeats):
                a, b = per_line("board", seed, rep, key), per_line("topics", seed, rep, key)
                if a is not None and b is not None and a.shape == b.shape:
                    between += list(np.abs(a - b))
            for path in PATHS:
                for rep in range(1, args.repeats):
                    a, b = per_line(path, seed, 0, key), per_line(path, seed, rep, key)
                    if a is not None and b is not None and a.shape == b.shape:
                        within += list(np.abs(a - b))
        if not between or not within:
            print(f"{key}: not enough finished runs to compare")
            continue
        mb, mw = float(np.mean(between)), float(np.mean(within))
        out[key] = {
            "board_vs_topics_mean": mb,
            "board_vs_topics_max": float(np.max(between)),
            "repeat_mean": mw,
            "repeat_max": float(np.max(within)),
            "n_between": len(between),
            "n_within": len(within),
        }
        print(
            f"{key}: |board - topics| per line mean {mb:.3f} m (max {np.max(between):.3f}, "
            f"{len(between)} pairs); the same seed and path run again: mean {mw:.3f} m "
            f"(max {np.max(within):.3f}, {len(within)} pairs); ratio {mb / mw:.2f}"
            if mw > 0
            else f"{key}: repeats identical; |board - topics| mean {mb:.3f} m"
        )
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {"runs": {f"{p}:{s}:{r}": v for (p, s, r), v in res.items()}, "summary": out},
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
