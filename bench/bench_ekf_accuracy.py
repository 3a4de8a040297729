#!/usr/bin/env python3
"""Accuracy and consistency of the Morvarid EKF over many seeds (simulated data).

The tests (src/morvarid_ekf/test/test_ekf_survey.py) check the issue's figures on
seed 0 and a small Monte Carlo set; this script shows how they spread over seeds, so a
pass is seen not to be a lucky seed and a fail to be the GNSS bias draw, not the filter.
For each seed: a 500 s simulated survey (three 150 m lines, 25 m apart, 1.1 m/s,
moderate gusts and waves) with the sim-default GNSS (0.7 m white + 0.2 m / 600 s
Gauss-Markov bias per axis), the filter with its defaults, and the same data with a
30 s GNSS outage (150-180 s) and one 50 m jump (first fix after 300 s). Printed per
seed and as pass counts:

- horizontal position RMSE (issue: <= 0.4 m), the RMS of the true GNSS bias over the run
  (the floor no sensor here removes), heading RMSE (<= 1 deg), surge RMSE (<= 0.05 m/s);
- fraction of steps with the 6-state NEES in the 95 % band (>= 0.9);
- outage: error at its end (<= 3 m) and 5 s after the fix returns (<= 0.5 m); jump
  rejected;
- with ``--white``: the NEES fraction of the filter that treats the bias as white noise
  (``gnss_bias_mode: white``), for comparison.

Usage: bench/bench_ekf_accuracy.py [--seeds 20] [--duration 500] [--white]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from morvarid_ekf.estimator import REJECTED, Estimator, GnssFix, GnssVelocity
from morvarid_ekf.synthetic import errors, nees, run_filter, simulate_survey
from morvarid_model.environment import EnvironmentParams
from scipy.stats import chi2

from morvarid_ekf.config import EkfConfig

LO, HI = chi2.ppf(0.025, 6), chi2.ppf(0.975, 6)


def nees_fraction(tr) -> float:
    z = nees(tr)
    return float(np.mean((z > LO) & (z < HI)))


def outage_events(run, a=150.0, b=180.0, jump_after=300.0):
    evs, jump = [], None
    for ev in run.events:
        if isinstance(ev, (GnssFix, GnssVelocity)) and a <= ev.t < b:
            continue
        if isinstance(ev, GnssFix) and jump is None and ev.t >= jump_after:
            ev = ev._replace(e=ev.e + 50.0)
            jump = len(evs)
        evs.append(ev)
    return evs, jump


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=500.0)
    ap.add_argument("--white", action="store_true", help="also run the white-bias filter")
    args = ap.parse_args()
    a, b = 150.0, 180.0
    rows = []
    start = time.perf_counter()
    header = (
        f"{'seed':>4} {'posRMSE':>8} {'biasRMS':>8} {'hdg deg':>8} {'surge':>7} "
        f"{'NEESin':>7} {'out end':>8} {'out+5s':>7} {'jump':>5}"
        + (f" {'white NEESin':>12}" if args.white else "")
    )
    print(header)
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        env = EnvironmentParams(
            gust_force=10.0, gust_moment=5.0, wave_force=10.0, wave_moment=5.0, seed=seed
        )
        run = simulate_survey(duration=args.duration, env=env, seed=seed)
        tr = run_filter(run, Estimator(EkfConfig()))
        e = errors(tr)
        pos = math.sqrt(np.mean(e[:, 0] ** 2 + e[:, 1] ** 2))
        bias = math.sqrt(np.mean(np.sum(run.gnss_bias[:, 1:] ** 2, axis=1)))
        hdg = math.degrees(math.sqrt(np.mean(e[:, 2] ** 2)))
        surge = math.sqrt(np.mean(e[:, 3] ** 2))
        nin = nees_fraction(tr)
        evs, jump = outage_events(run, a, b)
        tro = run_filter(run, Estimator(EkfConfig()), events=evs)
        eo = np.hypot(*errors(tro)[:, :2].T)
        k_end = np.flatnonzero(tro.t < b)[-1]
        k_back = np.flatnonzero(tro.t <= b + 5.0)[-1]
        rejected = jump is not None and tro.outcomes[jump] == REJECTED
        row = [seed, pos, bias, hdg, surge, nin, eo[k_end], eo[k_back], rejected]
        line = (
            f"{seed:4d} {pos:8.3f} {bias:8.3f} {hdg:8.3f} {surge:7.4f} {nin:7.3f} "
            f"{eo[k_end]:8.3f} {eo[k_back]:7.3f} {('yes' if rejected else 'NO'):>5}"
        )
        if args.white:
            trw = run_filter(run, Estimator(EkfConfig(gnss_bias_mode="white")))
            wn = nees_fraction(trw)
            row.append(wn)
            line += f" {wn:12.3f}"
        rows.append(row)
        print(line, flush=True)
    r = np.array([[float(v) for v in row] for row in rows])
    n = len(r)
    print(f"\n{n} seeds, {time.perf_counter() - start:.0f} s")
    print(
        f"position RMSE <= 0.4 m     : {int(np.sum(r[:, 1] <= 0.4))}/{n} "
        f"(median {np.median(r[:, 1]):.3f} m, max {r[:, 1].max():.3f} m; "
        f"runs whose bias RMS alone exceeds 0.4 m: {int(np.sum(r[:, 2] > 0.4))})"
    )
    print(
        f"heading RMSE <= 1 deg      : {int(np.sum(r[:, 3] <= 1.0))}/{n} "
        f"(max {r[:, 3].max():.3f} deg)"
    )
    print(
        f"surge RMSE <= 0.05 m/s     : {int(np.sum(r[:, 4] <= 0.05))}/{n} "
        f"(max {r[:, 4].max():.4f} m/s)"
    )
    print(
        f"NEES in band >= 90 %       : {int(np.sum(r[:, 5] >= 0.9))}/{n} "
        f"(median {np.median(r[:, 5]):.3f}, min {r[:, 5].min():.3f})"
    )
    print(
        f"outage end error <= 3 m    : {int(np.sum(r[:, 6] <= 3.0))}/{n} "
        f"(max {r[:, 6].max():.3f} m)"
    )
    print(
        f"5 s after return <= 0.5 m  : {int(np.sum(r[:, 7] <= 0.5))}/{n} "
        f"(max {r[:, 7].max():.3f} m)"
    )
    print(f"50 m jump rejected         : {int(np.sum(r[:, 8]))}/{n}")
    if args.white:
        print(
            f"white-bias NEES in band >= 90 %: {int(np.sum(r[:, 9] >= 0.9))}/{n} "
            f"(median {np.median(r[:, 9]):.3f})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
