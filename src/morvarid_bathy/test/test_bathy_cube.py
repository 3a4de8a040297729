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
