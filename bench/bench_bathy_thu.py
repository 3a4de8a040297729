#!/usr/bin/env python3
"""THU against the real EKF's pose covariance over many seeds (SIMULATED; issue 14).

One graph run draws the GNSS receiver's slow bias (0.2 m per axis, 600 s) once, so its
share of horizontal errors inside THU is one draw, not a calibration. This bench runs
the real EKF (morvarid_ekf.synthetic: the simulated sensors' errors, no node graph) on
``--seeds`` 500 s surveys and places the port transducer (lever arm 0.6 m to port) as
the chain does: the estimated pose plus the lever arm rotated by the estimated heading,
against the true pose plus the lever arm rotated by the true heading. Its THU is
morvarid_bathy.uncertainty's, from the EKF's x/y/yaw covariance and the shipped vessel
file's budget. Printed: the share inside per seed and pooled (target 93-97 %).

Usage: bench/bench_bathy_thu.py [--seeds 20] [--duration 500]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from morvarid_bathy import s44, uncertainty, vessel
from morvarid_ekf.estimator import Estimator
from morvarid_ekf.synthetic import run_filter, simulate_survey
from morvarid_model.environment import EnvironmentParams

from morvarid_ekf.config import EkfConfig


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--duration", type=float, default=500.0)
    args = ap.parse_args()
    v = vessel.load(vessel.default_path())
    tr = v.transducer("port")
    ref = v.reference_lever_arm()
    lx, ly = tr.lever_arm[0] - ref[0], tr.lever_arm[1] - ref[1]
    bud = v.budget
    start = time.perf_counter()
    inside = total = 0
    print(f"{'seed':>4} {'RMS m':>6} {'THU mean':>8} {'inside':>7}")
    for seed in range(args.seeds):
        env = EnvironmentParams(gust_force=10.0, gust_moment=5.0, wave_force=10.0,
                                wave_moment=5.0, seed=seed)  # fmt: skip
        run = simulate_survey(duration=args.duration, env=env, seed=seed)
        f = run_filter(run, Estimator(EkfConfig()), eval_every=0.2)
        x, P, truth = f.x, f.P, f.truth
        place = []
        for state in (x, truth):
            c, s = np.cos(state[:, 2]), np.sin(state[:, 2])
            place.append((state[:, 0] + c * lx - s * ly, state[:, 1] + s * lx + c * ly))
        dh = np.hypot(place[0][0] - place[1][0], place[0][1] - place[1][1])
        speed = np.hypot(truth[:, 3], truth[:, 4])
        sig, _ = uncertainty.horizontal_sigma(
            var_x=P[:, 0, 0], var_y=P[:, 1, 1], cov_xy=P[:, 0, 1],
            fallback=bud.horizontal_position, yaw=x[:, 2], lever_x=lx, lever_y=ly,
            sigma_yaw=np.sqrt(P[:, 2, 2]), lever_sigma=bud.lever_arm, speed=speed,
            sigma_latency=bud.latency,
        )  # fmt: skip
        thu = s44.horizontal_95(sig)
        hit = dh <= thu
        inside += int(hit.sum())
        total += len(hit)
        print(f"{seed:4d} {np.sqrt(np.mean(dh**2)):6.3f} {thu.mean():8.3f} {hit.mean():7.3f}",
              flush=True)  # fmt: skip
    print(f"\n{args.seeds} seeds, {time.perf_counter() - start:.0f} s: "
          f"{100 * inside / total:.1f} % of {total} placement errors inside their THU "
          "(target 93-97 %)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
