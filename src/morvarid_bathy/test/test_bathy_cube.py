"""CUBE: robust to outliers where the mean is not, several hypotheses on a step."""

from __future__ import annotations

import numpy as np
import pytest
from morvarid_bathy import cube, grid


def _soundings(n, rng, depth_fn, outlier_rate=0.0):
    x = rng.uniform(0.0, 20.0, n)
    y = rng.uniform(0.0, 10.0, n)
    z = depth_fn(x, y) + rng.normal(0.0, 0.03, n)
    bad = rng.random(n) < outlier_rate
    z = np.where(bad, z + 1.0, z)
    return x, y, z, np.full(n, 0.08), np.full(n, 0.5)


def test_cube_ignores_outliers_that_bias_the_mean():
    rng = np.random.default_rng(8)
    x, y, z, tvu, thu = _soundings(4000, rng, lambda x, y: np.full_like(x, 6.0), 0.08)
    spec = grid.GridSpec(x0=0.0, y1=10.0, resolution=2.0, ncols=10, nrows=5)
    g, extra = cube.cube_grid(x, y, z, tvu, thu, spec)
    mean = grid.weighted_grid(x, y, z, tvu, spec)
    assert np.all(np.isfinite(g.depth))
    assert np.max(np.abs(g.depth - 6.0)) < 0.01
    assert np.median(mean.depth - 6.0) > 0.05  # the mean is pulled deeper by the outliers
    assert np.all(extra["hypotheses"] >= 2)  # the outliers live in a hypothesis of their own
    assert np.all(extra["strength"] > 0.8)
    assert np.all(g.uncertainty > 0) and np.all(g.uncertainty < 0.08)


def test_cube_keeps_two_surfaces_apart_and_picks_the_better_supported():
    rng = np.random.default_rng(9)
    # 70 % of the soundings at 6 m, 30 % at 7 m in the same place (e.g. a second echo)
    x, y, z, tvu, thu = _soundings(3000, rng, lambda x, y: np.full_like(x, 6.0))
    z = np.where(rng.random(len(z)) < 0.3, z + 1.0, z)
    spec = grid.GridSpec(x0=0.0, y1=10.0, resolution=2.0, ncols=10, nrows=5)
    g, extra = cube.cube_grid(x, y, z, tvu, thu, spec)
    assert np.all(np.abs(g.depth - 6.0) < 0.02)
    assert np.all(g.shoalest < 6.1)
    assert np.all(extra["hypotheses"] >= 2)


def test_cube_is_deterministic_and_validates_its_settings():
    rng = np.random.default_rng(1)
    x, y, z, tvu, thu = _soundings(500, rng, lambda x, y: 5.0 + 0.05 * x)
    spec = grid.GridSpec.covering(x, y, 2.0)
    a, _ = cube.cube_grid(x, y, z, tvu, thu, spec)
    b, _ = cube.cube_grid(x, y, z, tvu, thu, spec)
    assert np.array_equal(a.depth, b.depth, equal_nan=True)
    with pytest.raises(ValueError):
        cube.CubeConfig(queue_length=4).validate()


def test_soundings_on_one_side_of_a_node_on_a_slope_widen_its_uncertainty():
    """Single-beam lines at y = 2, 6.5 and 8.5 m on a 10 % North slope, a 2 m grid with
    node rows at y = 9, 7, 5, 3, 1: the y = 5 nodes see only the line 1.5 m North of
    them, so their mean is that line's depth (0.15 m deeper than theirs). The
    uncertainty holds it through the grid's gradient times the soundings' centroid
    offset; without that term it is the soundings' 1 cm spread."""
    n = 400
    x = np.linspace(0.0, 20.0, n)
    rng = np.random.default_rng(3)
    ys = np.concatenate([np.full(n, v) for v in (2.0, 6.5, 8.5)])
    xs = np.concatenate([x, x, x])
    zs = 6.0 + 0.1 * ys + rng.normal(0.0, 0.01, len(ys))
    spec = grid.GridSpec(x0=0.0, y1=10.0, resolution=2.0, ncols=10, nrows=5)
    tvu = np.full(len(ys), 0.04)
    g, _ = cube.cube_grid(xs, ys, zs, tvu, np.full(len(ys), 0.1), spec)
    row = 2  # node centres at y = 5
    assert spec.node_centres()[1][row] == 5.0
    err = np.abs(g.depth[row] - (6.0 + 0.1 * 5.0))
    assert np.all(np.isfinite(err))
    assert np.all(err > 0.1)  # the mean is the depth under the line, not the node's
    assert np.all(err <= g.uncertainty[row])
