"""Speed of the pure hull model: simulated seconds per wall second at 100 Hz, one core.

Runs ``morvarid_model.hull_sim.HullSimulator`` (RK4, thruster lag) for a fixed number
of steps in three settings (calm water; current plus gusts and waves; a controller
callback each step, as the closed-loop tests use it) and ``dynamics.rk4_step`` (the numpy
reference) for comparison, and prints each figure and its ratio to the 2000x target.

    /work/main/.venv/bin/python bench/bench_model.py [--steps N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from morvarid_model.environment import EnvironmentParams
from morvarid_model.hull_sim import HullSimulator
from morvarid_model.params import MORVARID

from morvarid_model import dynamics

TARGET = 2000.0
DT = 0.01


def _best_of(fn, repeats=3):
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=100_000)
    args = ap.parse_args()
    n = args.steps
    disturbed = EnvironmentParams(
        current_east=0.1,
        current_var_amplitude=0.05,
        gust_force=20.0,
        gust_moment=5.0,
        wave_force=10.0,
        wave_moment=3.0,
    )

    def calm():
        sim = HullSimulator(dt=DT)
        for _ in range(n):
            sim.step(60.0, 62.0)

    def env():
        sim = HullSimulator(dt=DT, env=disturbed)
        for _ in range(n):
            sim.step(60.0, 62.0)

    def controlled():
        sim = HullSimulator(dt=DT)
        sim.run(n * DT, lambda t, s: (60.0 - 20.0 * s[5], 60.0 + 20.0 * s[5]), record_every=100)

    m = max(n // 20, 1000)

    def numpy_ref():
        s = np.zeros(6)
        tau = np.array([120.0, 0.0, 1.2])
        for _ in range(m):
            s = dynamics.rk4_step(s, tau, DT, MORVARID)

    print(f"pure hull model, dt = {DT} s (100 Hz), one core, {n} steps, best of 3")
    for name, fn, steps in (
        ("HullSimulator calm", calm, n),
        ("HullSimulator current+gusts+waves", env, n),
        ("HullSimulator.run with controller", controlled, n),
        ("dynamics.rk4_step (numpy reference)", numpy_ref, m),
    ):
        wall = _best_of(fn)
        speed = steps * DT / wall
        print(
            f"  {name:38s} {speed:9.0f} sim s / wall s   {wall / steps * 1e6:6.2f} us/step   "
            f"ratio to {TARGET:.0f}x target: {speed / TARGET:5.2f}"
        )


if __name__ == "__main__":
    main()
