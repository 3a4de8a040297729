"""Gridding speed: 10^6 soundings, this package's bincount mean against scipy.

    .venv/bin/python bench/bench_bathy.py [--n 1000000] [--resolution 2.0] [--repeat 3]

In the same run, best of ``--repeat`` each, on the same random (SIMULATED) soundings
over a 600 m x 300 m area:

- baseline: ``scipy.stats.binned_statistic_2d(x, y, z, "mean")`` on the grid's edges;
- ``morvarid_bathy.grid.plain_mean`` (np.bincount): must be identical to 1e-9;
- ``morvarid_bathy.grid.weighted_grid`` (the product's grid: weighted mean, count,
  std, shoalest, uncertainty), for its own throughput;
- ``morvarid_bathy.cube.cube_grid`` on the first ``--cube-n`` soundings (pure Python:
  one pass per sounding and node), its throughput.

Prints the times, the largest difference and the ratio scipy / plain mean.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from morvarid_bathy import cube, grid
from scipy.stats import binned_statistic_2d


def best(fn, repeat: int):
    out, t_best = None, float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t_best = min(t_best, time.perf_counter() - t0)
    return out, t_best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--resolution", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cube-n", type=int, default=20_000)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    x = rng.uniform(711000.25, 711599.75, args.n)
    y = rng.uniform(4081000.25, 4081299.75, args.n)
    z = 6.0 + 0.02 * (y - 4081000.0) + rng.normal(0, 0.05, args.n)
    tvu = rng.uniform(0.08, 0.2, args.n)
    spec = grid.GridSpec.covering(x, y, args.resolution)
    xe = spec.x0 + np.arange(spec.ncols + 1) * spec.resolution
    ye = spec.y1 - np.arange(spec.nrows + 1)[::-1] * spec.resolution

    ref, t_scipy = best(
        lambda: binned_statistic_2d(x, y, z, "mean", bins=[xe, ye]).statistic.T[::-1, :],
        args.repeat,
    )
    mine, t_mine = best(lambda: grid.plain_mean(x, y, z, spec), args.repeat)
    _, t_w = best(lambda: grid.weighted_grid(x, y, z, tvu, spec), args.repeat)
    m = min(args.cube_n, args.n)
    thu = np.full(m, 1.0)
    _, t_cube = best(lambda: cube.cube_grid(x[:m], y[:m], z[:m], tvu[:m], thu, spec), 1)
    both = np.isfinite(ref)
    same_nodes = bool(np.array_equal(both, np.isfinite(mine)))
    diff = float(np.max(np.abs(mine[both] - ref[both])))
    print(f"{args.n} SIMULATED soundings, {spec.nrows} x {spec.ncols} nodes at {spec.resolution} m")
    print(f"scipy binned_statistic_2d mean : {t_scipy * 1e3:8.1f} ms")
    print(f"morvarid_bathy plain_mean      : {t_mine * 1e3:8.1f} ms")
    print(f"morvarid_bathy weighted_grid   : {t_w * 1e3:8.1f} ms (weighted mean, count, std, "
          f"shoalest, uncertainty: {args.n / t_w / 1e6:.1f} M soundings/s)")  # fmt: skip
    print(f"morvarid_bathy cube_grid       : {t_cube * 1e3:8.1f} ms for {m} soundings "
          f"({m / t_cube / 1e3:.1f} k soundings/s)")  # fmt: skip
    print(f"max |plain_mean - scipy| = {diff:.3g} m, same empty nodes: {same_nodes}")
    print(f"speed ratio scipy / plain_mean = {t_scipy / t_mine:.2f}x")
    ok = same_nodes and diff <= 1e-9
    if not ok:
        print("FAIL: the plain mean differs from scipy's")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
