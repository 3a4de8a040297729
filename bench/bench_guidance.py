"""Benchmark of the morvarid_guidance laws on the paper's Caspian field mission (simulated).

For each algorithm (search_ball, los, ilos, alos) the pure closed loop
(``morvarid_guidance.closed_loop``: planner + guidance + mixer + the 3-DOF hull
simulator, truth state fed to guidance) runs the field mission (three 150 m lines 25 m
apart, 1.1 m/s) in calm water and with a 0.2 m/s current across the lines (toward the
South) plus a 2 deg thruster misalignment, and prints the per-line Table 3 statistics
(signed cross-track error, + to port of each line; the fixed-frame means, + North, on
the side), the turn overshoot, where the boat stopped, and the guidance update cost.

Cost: the mean wall-clock microseconds of one ``Guidance.update`` per algorithm, and
the ratio to one ``HullSimulator.step`` measured in the same run (the ratio is the
number to compare across machines).

    .venv/bin/python bench/bench_guidance.py [--skip-start 10] [--noise]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from morvarid_guidance.closed_loop import Noise, run_closed_loop
from morvarid_guidance.line_stats import format_table, line_statistics, turn_overshoot
from morvarid_guidance.mission import load_mission
from morvarid_guidance.planner import plan_survey
from morvarid_guidance.planner_node import resolve_mission_file
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.thrusters import ThrusterParams

ALGORITHMS = ("search_ball", "los", "ilos", "alos")


def sim_step_us(n: int = 20000) -> float:
    sim = HullSimulator(dt=0.05, x0=[0, 0, 0, 1.1, 0, 0])
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step(55.0, 56.0)
    return 1e6 * (time.perf_counter() - t0) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-start", type=float, default=10.0, help="m left out at line starts")
    ap.add_argument("--noise", action="store_true", help="add white measurement noise")
    args = ap.parse_args()
    plan = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
    scenarios = {
        "calm": {},
        "current 0.2 m/s S + 2 deg misalignment": {
            "env": EnvironmentParams(current_north=-0.2),
            "thrusters": ThrusterParams(misalignment=math.radians(2.0)),
        },
    }
    noise = (
        Noise(position=0.1, heading=math.radians(0.5), velocity=0.02, yaw_rate=0.002)
        if args.noise
        else None
    )
    base = sim_step_us()
    print(f"simulated; field mission {len(plan.lines)} lines, {plan.length:.0f} m of path")
    print(f"baseline: HullSimulator.step {base:.1f} us")
    costs: dict[str, list[float]] = {a: [] for a in ALGORITHMS}
    for name, kw in scenarios.items():
        print(f"\n=== {name}{' (noisy measurements)' if noise else ''}")
        for alg in ALGORITHMS:
            c0 = time.perf_counter()
            r = run_closed_loop(plan, alg, noise=noise, **kw)
            wall = time.perf_counter() - c0
            costs[alg].append(r.guidance_step_us)
            lines = np.where(r.segment_code == 2, r.line, -1)
            st = line_statistics(r.xy, plan, lines, skip_start=args.skip_start)
            fixed = line_statistics(r.xy, plan, lines, skip_start=args.skip_start, frame="fixed")
            ov = turn_overshoot(r.xy, plan)
            fs = r.final_state
            dist = float(np.hypot(*(fs[:2] - plan.points[-1])))
            print(
                format_table(
                    st,
                    f"-- {alg}: done at {r.done_time} s, stopped {dist:.2f} m from the last "
                    f"point (speed {math.hypot(fs[3], fs[4]):.3f} m/s), turn overshoot "
                    f"{', '.join(f'{x:.2f}' for x in ov)} m, {wall:.2f} s wall",
                )
            )
            print(
                "     fixed-frame means (+ North): "
                + ", ".join(f"{s.direction} {s.mean:+.3f}" for s in fixed)
            )
    print("\nguidance update cost (mean over the runs)")
    for alg in ALGORITHMS:
        us = float(np.mean(costs[alg]))
        print(f"  {alg:12s} {us:7.1f} us   {us / base:5.2f} x HullSimulator.step")


if __name__ == "__main__":
    main()
